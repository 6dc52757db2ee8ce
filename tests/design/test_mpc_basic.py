"""MPC on OSQP in closed loop on the reduced plant: limits, records, fallback (see also test_mpc.py)."""

import numpy as np
import pytest

from ptwctl.design.base import InputLimit
from ptwctl.design.linear_loop import simulate_linear
from ptwctl.design.mpc import design_mpc
from ptwctl.validation.manoeuvres import lane_change


@pytest.fixture(scope="module")
def plant20(family):
    return family.at(20.0)


def test_steer_torque_limit_is_never_exceeded(family, plant20):
    limits = {"steer_torque": InputLimit(-15.0, 15.0, 600.0), "torso_torque": InputLimit(-150.0, 150.0),
              "pelvis_force": InputLimit(-500.0, 500.0)}
    controller = design_mpc(family, speeds=20.0, limits=limits)
    ride = lane_change(20.0)
    run = simulate_linear(plant20, controller, ride.path.curvature_at, ride.duration)
    torque = run.signal("steer_torque")
    assert np.max(np.abs(torque)) <= 15.0 + 1e-9
    assert np.max(np.abs(torque)) > 14.0  # the limit binds
    assert len(controller.log) == run.time.size
    assert all("status" in record and "fallback" in record for record in controller.log)


def test_a_failed_solve_falls_back_to_the_lqr_and_says_so(family, plant20, monkeypatch):
    controller = design_mpc(family, speeds=20.0)

    def fail():
        raise RuntimeError("forced failure")
    monkeypatch.setattr(controller, "_solve", fail)
    ride = lane_change(20.0)
    run = simulate_linear(plant20, controller, ride.path.curvature_at, 1.0)
    assert all(record["fallback"] for record in controller.log)
    assert np.all(np.isfinite(run.states))
