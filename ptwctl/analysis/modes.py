"""Modal analysis over speed: eigenvalues tracked by eigenvector continuity, modes named by shape."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ModalSweep", "eigen_sweep", "track_modes", "name_mode", "energy_shares", "critical_speeds", "WOBBLE_MIN_HZ",
           "TYRE_SLIP_MIN_RATE"]


@dataclass
class ModalSweep:
    """Eigenvalues of a family of linear models over speed, as tracked modes.

    Attributes
    ----------
    speeds : ndarray, shape (S,)
        m/s, increasing.
    eigenvalues : ndarray of complex, shape (M, S)
        One row per tracked mode (one member of each complex pair, Im >= 0);
        NaN where the mode does not exist at that speed (e.g. two real roots
        that have merged into a pair).
    names : tuple of str, length M
        Unique mode names (``"weave"``, ``"wobble"``, ``"capsize"``, ...).
    shapes : ndarray of complex, shape (M, S, n)
        Unit-norm eigenvectors over ``state_names``, phase set so the largest
        component is real and positive; NaN where the mode is absent.
    state_names : tuple of str, length n
    """

    speeds: np.ndarray
    eigenvalues: np.ndarray
    names: tuple
    shapes: np.ndarray
    state_names: tuple

    @property
    def real(self) -> np.ndarray:
        """Real parts (1/s), shape (M, S)."""
        return self.eigenvalues.real

    @property
    def imag(self) -> np.ndarray:
        """Imaginary parts (rad/s), shape (M, S)."""
        return self.eigenvalues.imag

    @property
    def frequency_hz(self) -> np.ndarray:
        """Damped frequency |Im|/2pi (Hz), shape (M, S)."""
        return np.abs(self.eigenvalues.imag) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """-Re/|lambda| (1; 1 for stable real roots, -1 for unstable), shape (M, S)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return -self.eigenvalues.real / np.abs(self.eigenvalues)

    def index(self, name: str) -> int:
        """Row of a named mode."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"mode {name!r}: not in this sweep; modes: {', '.join(self.names)}") from None


#: Groups of generalised speeds whose share of a mode's kinetic energy names it.
_GROUPS = {"lateral": ("roll_rate", "yaw_rate", "lateral_velocity"), "steer": ("steer_rate",),
           "frame twist": ("twist_rate",), "rider pelvis": ("pelvis_rate",), "rider torso": ("torso_rate",),
           "bounce": ("vertical_velocity",), "pitch": ("pitch_rate",), "front wheel hop": ("fork_rate",),
           "rear wheel hop": ("swing_arm_rate",), "surge": ("forward_velocity",),
           "front wheel spin": ("front_spin_rate",), "rear wheel spin": ("rear_spin_rate",)}
_LAGS = ("front_slip_lag", "rear_slip_lag")
_ANGLES = ("roll", "steer", "twist", "torso_lean", "pitch", "swing_arm")
#: Wobble is a steering oscillation at or above this frequency (Hz); a slower lateral oscillation is weave.
WOBBLE_MIN_HZ = 5.0
#: Real lateral or longitudinal modes faster than this (1/s) are tyre-slip modes.
TYRE_SLIP_MIN_RATE = 300.0


def energy_shares(shape: np.ndarray, state_names, mass_matrix: np.ndarray, speed_names) -> dict:
    """Share of a mode's kinetic energy in each group of generalised speeds.

    With ``w`` the speed part of the eigenvector and ``M`` the mass matrix,
    the kinetic energy ``w^H M w / 2`` splits exactly into the terms
    ``Re(conj(w_i) (M w)_i) / 2``; the shares are these summed per group
    (``_GROUPS``) over the total (they add up to 1; coupling can make a small
    one slightly negative).
    """
    index = {n: i for i, n in enumerate(state_names)}
    w = np.array([shape[index[n]] if n in index else 0.0 for n in speed_names])
    terms = np.real(np.conj(w) * (mass_matrix @ w))
    total = terms.sum()
    if not total > 0:  # no motion (a zero or a pure-lag mode)
        return {group: 0.0 for group in _GROUPS}
    position = {n: i for i, n in enumerate(speed_names)}
    return {group: float(sum(terms[position[n]] for n in names if n in position) / total)
            for group, names in _GROUPS.items()}


def name_mode(eigenvalue: complex, shape: np.ndarray, state_names, mass_matrix: np.ndarray, speed_names) -> str:
    """Name one mode from its shape.

    A real mode whose lagged slip angle exceeds every joint and body angle in
    it is a front or rear ``tyre lag`` (a first-order lag is real).  Otherwise the group with the largest
    kinetic-energy share (:func:`energy_shares`) decides: the lateral family
    (roll, yaw, sideslip, and steer) gives capsize (real, roll angle above
    steer angle), castering (real, steer-led), weave (oscillatory) or wobble
    (oscillatory, steer-led, at or above ``WOBBLE_MIN_HZ``);
    real lateral or longitudinal modes faster than ``TYRE_SLIP_MIN_RATE`` are
    ``tyre slip``; the other groups give their own names (frame twist, rider
    pelvis, rider torso, bounce, pitch, wheel hop, surge, wheel spin).
    """
    index = {n: i for i, n in enumerate(state_names)}
    shape = np.asarray(shape)
    angle = {n: abs(shape[index[n]]) for n in _ANGLES if n in index}
    lags = {n: abs(shape[index[n]]) for n in _LAGS if n in index}
    oscillatory = abs(eigenvalue.imag) > 1e-9 * max(1.0, abs(eigenvalue))
    if lags and not oscillatory and max(lags.values()) > max(angle.values(), default=0.0):
        return "front tyre lag" if lags.get("front_slip_lag", 0) >= lags.get("rear_slip_lag", 0) else "rear tyre lag"
    shares = energy_shares(shape, state_names, mass_matrix, speed_names)
    lateral_family = shares["lateral"] + shares["steer"]
    grouped = {**shares, "lateral": lateral_family}
    grouped.pop("steer")
    lead = max(grouped, key=grouped.get)
    frequency = abs(eigenvalue.imag) / (2 * np.pi)
    fast = not oscillatory and abs(eigenvalue) > TYRE_SLIP_MIN_RATE
    if lead == "lateral":
        if fast:
            return "tyre slip"
        steer_led = angle.get("steer", 0.0) > angle.get("roll", 0.0)
        if oscillatory:
            return "wobble" if steer_led and frequency >= WOBBLE_MIN_HZ else "weave"
        return "castering" if steer_led else "capsize"
    if fast and lead in ("surge", "front wheel spin", "rear wheel spin"):
        return "tyre slip"
    return lead


def _normalise(vector: np.ndarray) -> np.ndarray:
    vector = vector / np.linalg.norm(vector)
    k = np.argmax(np.abs(vector))
    return vector * (abs(vector[k]) / vector[k])


def _candidates(a: np.ndarray):
    values, vectors = np.linalg.eig(a)
    keep = values.imag >= -1e-9 * np.maximum(1.0, np.abs(values))
    values = np.where(np.abs(values.imag) <= 1e-9 * np.maximum(1.0, np.abs(values)), values.real + 0j, values)
    return values[keep], [_normalise(vectors[:, k]) for k in np.flatnonzero(keep)]


def track_modes(speeds, matrices, state_names, mass_matrices, speed_names, max_cost: float = 1.2) -> ModalSweep:
    """Track eigenvalues over speed by eigenvector continuity and name them.

    Parameters
    ----------
    speeds : array_like, shape (S,)
    matrices : sequence of ndarray, each (n, n)
        State matrices at the speeds.
    state_names : sequence of str, length n
    mass_matrices : sequence of ndarray
        The mass matrix at each speed (for naming, :func:`name_mode`).
    speed_names : sequence of str
        The generalised speeds the mass matrix refers to.
    max_cost : float
        Matches costlier than this start a new mode.  The cost of matching
        mode i to candidate j is ``1 - |v_i^H v_j| + |l_i - l_j| / (|l_i| + |l_j| + 1)``:
        eigenvector continuity first, eigenvalue distance to break ties
        between conjugates and repeated roots.

    Returns
    -------
    ModalSweep
    """
    from scipy.optimize import linear_sum_assignment
    speeds = np.asarray(speeds, float)
    tracks: list[dict] = []
    active: list[int] = []
    for k, a in enumerate(matrices):
        values, vectors = _candidates(np.asarray(a))
        taken = set()
        next_active = []
        if active:
            cost = np.array([[1 - abs(np.vdot(tracks[t]["vec"][k - 1], v))
                              + abs(tracks[t]["eig"][k - 1] - l) / (abs(tracks[t]["eig"][k - 1]) + abs(l) + 1)
                              for l, v in zip(values, vectors)] for t in active])
            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols):
                if cost[r, c] <= max_cost:
                    t = active[r]
                    tracks[t]["eig"][k], tracks[t]["vec"][k] = values[c], vectors[c]
                    taken.add(c)
                    next_active.append(t)
        for c in range(len(values)):
            if c not in taken:
                tracks.append({"eig": {k: values[c]}, "vec": {k: vectors[c]}})
                next_active.append(len(tracks) - 1)
        active = next_active
    names = []
    for track in tracks:
        votes = [name_mode(track["eig"][k], track["vec"][k], state_names, mass_matrices[k], speed_names)
                 for k in track["eig"]]
        names.append(max(set(votes), key=votes.count))
    slowest = [min(abs(v) for v in t["eig"].values()) for t in tracks]
    least_damped = [-max(v.real for v in t["eig"].values()) for t in tracks]
    unique = [""] * len(tracks)
    seen: dict = {}
    for m in np.argsort(least_damped):  # the least damped mode of a kind keeps the plain name
        seen[names[m]] = seen.get(names[m], 0) + 1
        unique[m] = names[m] if seen[names[m]] == 1 else f"{names[m]} {seen[names[m]]}"
    n_states = len(state_names)
    eigenvalues = np.full((len(tracks), speeds.size), np.nan + 0j)
    shapes = np.full((len(tracks), speeds.size, n_states), np.nan + 0j)
    for m, track in enumerate(tracks):
        for k, value in track["eig"].items():
            eigenvalues[m, k], shapes[m, k] = value, track["vec"][k]
    order = np.argsort(slowest)
    return ModalSweep(speeds, eigenvalues[order], tuple(unique[i] for i in order), shapes[order], tuple(state_names))


def eigen_sweep(model, speeds, max_cost: float = 1.2) -> ModalSweep:
    """Straight-running modes of the full model over speed.

    At each speed: trim, exact linearisation, eigen decomposition of the state
    matrix without the cyclic coordinates (x, y, yaw, wheel spin angles, whose
    zero eigenvalues carry no dynamics), then :func:`track_modes`.

    Parameters
    ----------
    model : ptwctl.plant.Model
    speeds : array_like
        m/s, increasing.

    Returns
    -------
    ModalSweep
    """
    import casadi as ca

    from ..plant.trim import CYCLIC_STATES, trim_straight
    speeds = np.asarray(speeds, float)
    keep = [i for i, n in enumerate(model.state_names) if n not in CYCLIC_STATES]
    names = [model.state_names[i] for i in keep]
    sym = model.symbolic
    mass = ca.Function("mass", [sym["x"]], [sym["mass_matrix"]])
    n_dof = sym["mass_matrix"].shape[0]
    speed_names = model.state_names[n_dof:2 * n_dof]
    jacobians = model.state_jacobians()
    matrices, masses = [], []
    for speed in speeds:
        operating = trim_straight(model, float(speed))
        a = np.array(jacobians(operating.state, operating.inputs, model.default_parameters)[1])
        matrices.append(a[np.ix_(keep, keep)])
        masses.append(np.array(mass(operating.state)))
    return track_modes(speeds, matrices, names, masses, speed_names, max_cost)


def _linear_at(model, speed, keep):
    from ..plant.trim import trim_straight
    operating = trim_straight(model, float(speed))
    a = np.array(model.state_jacobians()(operating.state, operating.inputs, model.default_parameters)[1])
    return a[np.ix_(keep, keep)]


def critical_speeds(model, sweep: ModalSweep, mode: str, tolerance: float = 1e-8) -> list[float]:
    """Speeds (m/s) where a mode's real part crosses zero, refined on the model.

    Each sign change of ``Re`` between neighbouring sweep speeds brackets a
    root, which Brent's method refines; at each trial speed the mode is the
    eigenvalue whose eigenvector best matches the sweep's shape at the
    bracket.  For the Whipple bicycle these are the weave speed (weave) and
    the capsize speed (capsize).
    """
    from scipy.optimize import brentq

    from ..plant.trim import CYCLIC_STATES
    keep = [i for i, n in enumerate(model.state_names) if n not in CYCLIC_STATES]
    row = sweep.index(mode)
    real = sweep.real[row]
    roots = []
    for k in range(sweep.speeds.size - 1):
        if not (np.isfinite(real[k]) and np.isfinite(real[k + 1])) or np.sign(real[k]) == np.sign(real[k + 1]):
            continue
        reference = sweep.shapes[row, k]

        def real_part(speed, reference=reference):
            values, vectors = np.linalg.eig(_linear_at(model, speed, keep))
            match = np.argmax([abs(np.vdot(reference, vectors[:, j] / np.linalg.norm(vectors[:, j])))
                               for j in range(values.size)])
            return values[match].real
        roots.append(float(brentq(real_part, sweep.speeds[k], sweep.speeds[k + 1], xtol=tolerance)))
    return roots
