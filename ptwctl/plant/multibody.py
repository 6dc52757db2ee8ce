"""Rigid-body tree -> compact equations of motion ``M(q) u' = f(q, u)`` (Kane's method).

Each body is given by its centre-of-mass position ``r(q)`` and its angular
velocity ``omega(q, u)`` (world frame, linear in the generalised speeds ``u``,
built recursively down the tree by the caller).  Then, with the kinematic
equations ``q' = W(q) u``,

* the partial velocities are ``J_v = d(r' )/du`` and ``J_w = d(omega)/du``;
* the mass matrix is ``M = sum m J_v^T J_v + J_w^T I J_w``;
* the velocity-dependent (bias) accelerations come from one directional
  derivative each, ``a0 = (d v/dq) q'`` and ``alpha0 = (d omega/dq) q'``, with
  ``u`` held fixed (casadi ``jtimes``, forward mode): no hessian of the kinetic
  energy is ever formed;
* an applied force ``F`` at a point of material velocity ``v_P`` contributes
  ``J_P^T F``, a torque ``T`` on a body ``J_w^T T``.

The result is ``M u' = Q - sum [m J_v^T a0 + J_w^T (I alpha0 + omega x I omega)]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

__all__ = ["Body", "KaneSystem"]


@dataclass
class Body:
    """A rigid body of the tree (symbolic).

    Attributes
    ----------
    name : str
    mass : float
        kg.
    position : casadi.SX, shape (3,)
        Centre of mass in the world frame, function of q.
    velocity : casadi.SX, shape (3,)
        Its time derivative (linear in u).
    angular_velocity : casadi.SX, shape (3,)
        World frame, linear in u.
    inertia : casadi.SX, shape (3, 3)
        Inertia tensor about the centre of mass in world axes.
    """

    name: str
    mass: float
    position: ca.SX
    velocity: ca.SX
    angular_velocity: ca.SX
    inertia: ca.SX


@dataclass
class KaneSystem:
    """Accumulates bodies and loads, then forms ``M`` and the right-hand side.

    Parameters
    ----------
    q, u : casadi.SX, shape (n,)
        Generalised coordinates and speeds (symbols).
    qdot : casadi.SX, shape (n,)
        The kinematic equations ``q' = W(q) u``.
    """

    q: ca.SX
    u: ca.SX
    qdot: ca.SX
    bodies: list = field(default_factory=list)
    _forcing: ca.SX = None

    def __post_init__(self):
        self._forcing = ca.SX.zeros(self.u.numel())

    def velocity_of(self, position: ca.SX) -> ca.SX:
        """Time derivative of a point position function of q (linear in u)."""
        return ca.jtimes(position, self.q, self.qdot)

    def add_body(self, name: str, mass: float, position: ca.SX, angular_velocity: ca.SX,
                 inertia_world: ca.SX) -> Body:
        """Add a body; returns it (with its velocity) for later loads."""
        body = Body(name, float(mass), position, self.velocity_of(position), angular_velocity, inertia_world)
        self.bodies.append(body)
        return body

    def add_force(self, point_velocity: ca.SX, force: ca.SX) -> None:
        """A force (world, N) applied at a material point whose velocity is ``point_velocity``."""
        self._forcing += ca.mtimes(ca.jacobian(point_velocity, self.u).T, force)

    def add_torque(self, angular_velocity: ca.SX, torque: ca.SX) -> None:
        """A torque (world, N m) on the body with ``angular_velocity``."""
        self._forcing += ca.mtimes(ca.jacobian(angular_velocity, self.u).T, torque)

    def add_generalised_force(self, index: int, value) -> None:
        """A generalised force on speed ``index`` (a joint torque or force pair)."""
        self._forcing[index] += value

    def mass_matrix_and_forcing(self) -> tuple[ca.SX, ca.SX]:
        """``(M, f)`` with ``M u' = f``."""
        n = self.u.numel()
        mass_matrix = ca.SX.zeros(n, n)
        forcing = ca.SX(self._forcing)
        for body in self.bodies:
            jac_w = ca.jacobian(body.angular_velocity, self.u)
            alpha0 = ca.jtimes(body.angular_velocity, self.q, self.qdot)
            inertia_w = body.inertia
            omega = body.angular_velocity
            mass_matrix += ca.mtimes([jac_w.T, inertia_w, jac_w])
            forcing -= ca.mtimes(jac_w.T, ca.mtimes(inertia_w, alpha0) + ca.cross(omega, ca.mtimes(inertia_w, omega)))
            if body.mass > 0:
                jac_v = ca.jacobian(body.velocity, self.u)
                a0 = ca.jtimes(body.velocity, self.q, self.qdot)
                mass_matrix += body.mass * ca.mtimes(jac_v.T, jac_v)
                forcing -= body.mass * ca.mtimes(jac_v.T, a0)
        return mass_matrix, forcing

    def kinetic_energy(self) -> ca.SX:
        """Total kinetic energy (J)."""
        total = 0
        for body in self.bodies:
            omega = body.angular_velocity
            total += 0.5 * body.mass * ca.dot(body.velocity, body.velocity)
            total += 0.5 * ca.dot(omega, ca.mtimes(body.inertia, omega))
        return total

    def momentum(self) -> tuple[ca.SX, ca.SX]:
        """Linear momentum (kg m/s) and angular momentum about the world origin (kg m^2/s)."""
        linear = ca.SX.zeros(3)
        angular = ca.SX.zeros(3)
        for body in self.bodies:
            p = body.mass * body.velocity
            linear += p
            angular += ca.cross(body.position, p) + ca.mtimes(body.inertia, body.angular_velocity)
        return linear, angular
