"""The biomechanical rider's passive force laws: pelvis on the seat, torso on the pelvis, arms.

Reference paper Table 2: the pelvis slides laterally on the seat against a
spring-damper (K_y, c_y); the upper body rolls on the pelvis about a
longitudinal hip axis against a torsional spring-damper (K_phiL, C_phiL); the
arms act about the steering axis between the rider and the handlebars
(K_H, C_H).  The rider's active efforts (``pelvis_force``, ``torso_torque``)
act in parallel with these passive elements.  Each law returns the generalised
force on its joint coordinate and its elastic potential.
"""

from __future__ import annotations

__all__ = ["spring_damper", "pelvis_load", "torso_load", "arms_load"]


def spring_damper(displacement, rate, stiffness: float, damping: float):
    """Linear spring-damper on a joint coordinate.

    Parameters
    ----------
    displacement, rate : float or casadi expression
        Joint coordinate (m or rad) and its rate.
    stiffness, damping : float
        N/m and N s/m, or N m/rad and N m s/rad.

    Returns
    -------
    generalised_force, potential
        ``-k q - c q'`` (N or N m) and ``k q^2 / 2`` (J).
    """
    return -stiffness * displacement - damping * rate, 0.5 * stiffness * displacement ** 2


def pelvis_load(offset, rate, pelvis: dict):
    """Seat-pelvis lateral spring-damper (offset positive to the rider's left, m)."""
    return spring_damper(offset, rate, pelvis["lateral_stiffness"], pelvis["lateral_damping"])


def torso_load(lean, rate, upper_body: dict):
    """Pelvis-torso roll spring-damper (lean relative to the pelvis, rad, positive to the right)."""
    return spring_damper(lean, rate, upper_body["lean_stiffness"], upper_body["lean_damping"])


def arms_load(steer, rate, arms: dict):
    """Arms about the steering axis between the rider (main frame) and the handlebars."""
    return spring_damper(steer, rate, arms["steer_stiffness"], arms["steer_damping"])
