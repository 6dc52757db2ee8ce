"""Equilibria of the full model: straight running at constant speed.

An equilibrium is a state and input at which every derivative vanishes except
those of the cyclic coordinates (x, y, yaw and the wheel spin angles), which
grow at constant rates.  The unknowns are solved by a damped Newton iteration
with exact casadi jacobians; the lateral states are zero by symmetry at
straight running, so the solve is robust at exactly zero steer and roll.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import TrimError
from .model import Model

__all__ = ["Trim", "trim_straight", "CYCLIC_STATES"]

#: Coordinates that do not enter the dynamics.
CYCLIC_STATES = ("x", "y", "yaw", "front_spin", "rear_spin")

_STRAIGHT_UNKNOWNS = ("z", "pitch", "fork_travel", "swing_arm", "front_spin_rate", "rear_spin_rate")
_STRAIGHT_RESIDUALS = ("vertical_velocity", "pitch_rate", "fork_rate", "swing_arm_rate", "forward_velocity",
                       "front_spin_rate", "rear_spin_rate")


@dataclass(frozen=True)
class Trim:
    """An equilibrium of the full model.

    Attributes
    ----------
    speed : float
        Forward speed (m/s).
    state : ndarray, shape (n_states,)
    inputs : ndarray, shape (n_inputs,)
    residual : float
        Largest |derivative| of the non-cyclic states at the solution.
    state_names, input_names : tuple of str
    """

    speed: float
    state: np.ndarray
    inputs: np.ndarray
    residual: float
    state_names: tuple
    input_names: tuple

    def value(self, name: str) -> float:
        """A state or input by name."""
        if name in self.state_names:
            return float(self.state[self.state_names.index(name)])
        return float(self.inputs[self.input_names.index(name)])


def _residual_function(model: Model, unknown_states, unknown_inputs, residual_states):
    sym = model.symbolic
    rows = [model.state_index(n) for n in residual_states]
    derivatives = ca.Function("f", [sym["x"], sym["u"], sym["p"]], [sym["xdot"][rows]])
    z = ca.SX.sym("z", len(unknown_states) + len(unknown_inputs))
    x = ca.SX.sym("x", sym["x"].numel())
    u = ca.SX.sym("u", sym["u"].numel())
    p = ca.SX.sym("p", sym["p"].numel())
    x_full, u_full = ca.SX(x), ca.SX(u)
    for k, name in enumerate(unknown_states):
        x_full[model.state_index(name)] = z[k]
    for k, name in enumerate(unknown_inputs):
        u_full[model.input_names.index(name)] = z[len(unknown_states) + k]
    residual = derivatives(x_full, u_full, p)
    return ca.Function("trim_residual", [z, x, u, p], [residual, ca.jacobian(residual, z)])


def _newton(function, z0, x, u, p, tolerance, max_iterations):
    z = np.array(z0, float)
    best = (np.inf, z.copy())
    for _ in range(max_iterations):
        r, jac = (np.array(v) for v in function(z, x, u, p))
        r = r.ravel()
        norm = np.max(np.abs(r))
        if norm < best[0]:
            best = (norm, z.copy())
        if norm < tolerance:
            return z, norm, True
        step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        scale = 1.0
        for _ in range(30):  # backtracking on the residual norm
            trial = z + scale * step
            r_trial = np.array(function(trial, x, u, p)[0]).ravel()
            if np.all(np.isfinite(r_trial)) and np.max(np.abs(r_trial)) < norm:
                break
            scale *= 0.5
        z = trial
    return best[1], best[0], False


def _assign(model, x, u, z, unknown_states, unknown_inputs):
    x, u = x.copy(), u.copy()
    for value, name in zip(z, unknown_states):
        x[model.state_index(name)] = value
    for value, name in zip(z[len(unknown_states):], unknown_inputs):
        u[model.input_names.index(name)] = value
    return x, u


def trim_straight(model: Model, speed: float, tolerance: float = 1e-9, max_iterations: int = 60) -> Trim:
    """Straight running at constant ``speed``: the in-plane equilibrium and the drive torque.

    Parameters
    ----------
    model : Model
    speed : float
        Forward speed (m/s), >= 0.
    tolerance : float
        Largest accepted |derivative| (SI units of each state's rate).

    Returns
    -------
    Trim

    Raises
    ------
    TrimError
        With the residual and the nearest point found.
    """
    unknown_states = [n for n in _STRAIGHT_UNKNOWNS if n in model.state_names]
    residuals = [n for n in _STRAIGHT_RESIDUALS if n in model.state_names]
    function = _residual_function(model, unknown_states, ["drive_torque"], residuals)
    x0 = model.rolling_state(speed)
    u0 = np.zeros(len(model.input_names))
    z0 = [x0[model.state_index(n)] for n in unknown_states] + [0.0]
    z, norm, ok = _newton(function, z0, x0, u0, model.default_parameters, tolerance, max_iterations)
    x, u = _assign(model, x0, u0, z, unknown_states, ["drive_torque"])
    if not ok:
        nearest = ", ".join(f"{n}={v:.4g}" for n, v in zip([*unknown_states, "drive_torque"], z))
        raise TrimError(f"straight running at {speed} m/s: no equilibrium found, residual {norm:.3g} "
                        f"at the nearest point ({nearest}); check the parameter set's suspension preloads")
    return Trim(float(speed), x, u, float(norm), model.state_names, model.input_names)
