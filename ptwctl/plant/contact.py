"""Exact contact of a toroidal tyre on a flat road, and the slips at the contact point.

The tyre is a torus: the wheel-plane circle of the crown centres (radius
``R - rho``) swept by the cross-section of radius ``rho`` (the crown radius;
0 gives a knife-edge wheel).  For a road plane with upward normal n and a wheel
of spin axis a (unit), the lowest point of the torus is exact for any roll,
pitch and steer:

* e = n - (a.n) a, |e| = cos(camber); d = -e/|e| points down in the wheel plane;
* crown centre K = C + (R - rho) d, lowest point K - rho n, whose height
  below the road is the radial penetration; the contact point P is its
  projection on the road, where the tyre forces act and the slips are taken;
* contact frame: l = (a x n)/|a x n| (forward), t = n x l (left), n (up);
* camber in Pacejka's sense (top toward +t) is gamma = -asin(a.n).

Slips use the velocity of the wheel material at P, v_P = v_C + w x (P - C):
kappa = -v_P.l / V, alpha = atan(-v_P.t / V), where V = sqrt((v_C.l)^2 + v0^2)
regularises the rolling speed so that low speed does not divide by zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

__all__ = ["ContactPoint", "toroidal_contact", "contact_slips"]

_UP = ca.DM([0.0, 0.0, 1.0])


@dataclass
class ContactPoint:
    """Geometry of one tyre-road contact (casadi expressions, world frame).

    Attributes
    ----------
    point : (3,) contact point P on the road (m)
    height : scalar, height of the undeformed torus' lowest point (m); negative
        means the tyre penetrates the road by -height
    forward, lateral : (3,) unit vectors l and t of the contact frame
    camber : scalar (rad), Pacejka sign (top toward +t positive)
    """

    point: ca.SX
    height: ca.SX
    forward: ca.SX
    lateral: ca.SX
    camber: ca.SX


def toroidal_contact(centre, spin_axis, radius: float, crown_radius: float) -> ContactPoint:
    """Lowest point of a toroidal tyre on the road z = 0.

    Parameters
    ----------
    centre : casadi.SX, shape (3,)
        Wheel centre, world frame (m).
    spin_axis : casadi.SX, shape (3,)
        Unit spin axis, world frame (pointing to the wheel's left when upright).
    radius, crown_radius : float
        Unloaded outer radius R and cross-section radius rho (m), rho < R.
    """
    a_up = spin_axis[2]
    in_plane_up = _UP - a_up * spin_axis
    cos_camber = ca.sqrt(ca.dot(in_plane_up, in_plane_up))
    down = -in_plane_up / cos_camber
    lowest = centre + (radius - crown_radius) * down - crown_radius * _UP
    point = ca.vertcat(lowest[0], lowest[1], 0)
    forward = ca.vertcat(spin_axis[1], -spin_axis[0], 0) / cos_camber
    lateral = ca.cross(_UP, forward)
    return ContactPoint(point, lowest[2], forward, lateral, -ca.asin(a_up))


def contact_slips(contact: ContactPoint, centre_velocity, material_velocity, speed_floor: float):
    """Slip ratio, slip angle (Pacejka signs) and the regularised rolling speed.

    Parameters
    ----------
    contact : ContactPoint
    centre_velocity : (3,) velocity of the wheel centre (m/s)
    material_velocity : (3,) velocity of the wheel material at the contact point (m/s)
    speed_floor : float
        v0 in V = sqrt(v_x^2 + v0^2) (m/s).

    Returns
    -------
    slip_ratio, slip_angle, rolling_speed : casadi.SX
        kappa (1), alpha (rad), V (m/s).
    """
    rolling = ca.dot(centre_velocity, contact.forward)
    speed = ca.sqrt(rolling ** 2 + speed_floor ** 2)
    slip_ratio = -ca.dot(material_velocity, contact.forward) / speed
    slip_angle = ca.atan(-ca.dot(material_velocity, contact.lateral) / speed)
    return slip_ratio, slip_angle, speed
