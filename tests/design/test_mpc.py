"""Linear MPC on OSQP: equivalence with the infinite-horizon preview LQR, closed loops, fallback, QP built once."""

import dataclasses
from types import SimpleNamespace

import control
import numpy as np
import osqp
import pytest
import scipy.linalg

from ptwctl.design.base import DEFAULT_LIMITS, InputLimit, Preview
from ptwctl.design.linear_loop import simulate_linear
from ptwctl.design.mpc import MPC_PRESETS, MPCController, MPCWeights, design_mpc, lane_violations, solve_statistics
from ptwctl.errors import DesignError
from ptwctl.validation.manoeuvres import lane_change
from tests.tolerances import (MPC_LANE_SLACK_ATOL, MPC_PREVIEW_LQR_RTOL, MPC_SOFT_LANE_ATOL,
                              MPC_SOFT_LANE_MOVE_RTOL, MPC_SPEED_UPDATE_RTOL, MPC_STEER_LIMIT_ATOL)

CONTROLLED = ("steer_torque", "torso_torque", "pelvis_force")
#: OSQP settings of the exactness tests: tolerances far below the 1e-4 asked, polished (1e-9 and
#: below stall on the duality-gap check at 10 m/s, round-off of an objective ~1e-6).
ACCURATE = {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 20000, "polishing": True}
#: A steer-torque limit that binds in the lane changes (the unconstrained MPC peaks at
#: 3.4, 22 and 52 N m at 10, 20 and 30 m/s).
TIGHT_LIMITS = {**DEFAULT_LIMITS, "steer_torque": InputLimit(-15.0, 15.0, 600.0)}
#: ...and at each speed of the closed-loop test (15 N m does not bind at 10 m/s).
BINDING_STEER_LIMIT = {10.0: 2.5, 20.0: 15.0, 30.0: 15.0}


def preview_lqr_input(plant, weights, sample_time, x, curvature, previous_steer, n_preview):
    """Sharp's preview LQR, built here independently of ptwctl: the ZOH plant plus the previous
    steer torque (for the rate weight) plus a shift register of ``n_preview`` curvature samples
    spaced one sample (the newest enters at the far end), solved by scipy's DARE."""
    discrete = control.c2d(plant, sample_time, method="zoh")
    labels = list(discrete.input_labels)
    a = np.asarray(discrete.A)
    b = np.asarray(discrete.B)[:, [labels.index(n) for n in CONTROLLED]]
    e = np.asarray(discrete.B)[:, labels.index("path_curvature")]
    nx, nu = b.shape
    q = np.diag([weights.state_weights.get(n, 0.0) for n in plant.state_labels])
    r = np.diag([weights.input_weights[n] for n in CONTROLLED])
    rho = weights.steer_torque_rate / sample_time ** 2
    steer = np.eye(nu)[0]
    n = nx + 1 + n_preview
    a_aug = np.zeros((n, n))
    a_aug[:nx, :nx] = a
    a_aug[:nx, nx + 1] = e  # the plant sees the register's first sample, the curvature now
    a_aug[nx + 1:, nx + 1:] = np.eye(n_preview, k=1)  # shift; the new sample enters at the far end
    b_aug = np.vstack([b, steer, np.zeros((n_preview, nu))])
    q_aug = scipy.linalg.block_diag(q, rho, np.zeros((n_preview, n_preview)))
    r_aug = r + rho * np.outer(steer, steer)
    cross = np.zeros((n, nu))
    cross[nx] = -rho * steer  # rho (tau - tau_prev)^2 = rho tau^2 - 2 rho tau_prev tau + rho tau_prev^2
    riccati = scipy.linalg.solve_discrete_are(a_aug, b_aug, q_aug, r_aug, s=cross)
    gain = np.linalg.solve(r_aug + b_aug.T @ riccati @ b_aug, b_aug.T @ riccati @ a_aug + cross.T)
    register = np.zeros(n_preview)
    register[:curvature.size] = curvature
    return -gain @ np.concatenate([x, [previous_steer], register])


def _measurement(plant, x, speed):
    measurement = dict(zip(plant.state_labels, x))
    measurement["speed"] = speed
    return measurement


def _bump(horizon, sample_time, amplitude):
    """Curvature nonzero only inside the horizon: a smooth bump over samples 5 .. horizon - 5."""
    k = np.arange(horizon)
    shape = np.where((k >= 5) & (k <= horizon - 5), np.sin(np.pi * (k - 5) / (horizon - 10)) ** 2, 0.0)
    return amplitude * shape


@pytest.mark.parametrize("speed", [10.0, 20.0, 30.0])
@pytest.mark.parametrize("rate_weight", [0.0, 1e-6])
@pytest.mark.parametrize("warm", [True, False])
def test_first_move_equals_the_infinite_horizon_preview_lqr(family, speed, rate_weight, warm, monkeypatch):
    """With a DARE terminal cost, the N-step MPC without active constraints is the infinite-horizon LQ
    problem cut at N with its exact cost-to-go.  Its preview ends at N: the curvature beyond the
    horizon is taken as zero.  The preview LQR sees a longer register (N + 40 samples); it agrees
    with the MPC exactly when the curvature there is zero too, hence a bump that ends inside the
    horizon.  Small state and curvature (1e-4 1/m) keep every constraint inactive."""
    horizon, sample_time = 60, 0.02
    plant = family.at(speed)
    weights = dataclasses.replace(MPC_PRESETS["medium"], steer_torque_rate=rate_weight)
    controller = MPCController(family, weights, horizon, sample_time, speed=speed, solver_settings=ACCURATE)
    if not warm:  # make OSQP solve from zero rather than confirm the unconstrained optimum
        monkeypatch.setattr(controller, "_warm_start",
                            lambda *args: (np.zeros(controller.n_variables), np.zeros(controller.n_constraints)))
    x = np.zeros(len(plant.state_labels))
    for name, value in (("lateral_error", 0.01), ("heading_error", -0.002), ("roll", 0.004), ("roll_rate", -0.01)):
        x[plant.state_labels.index(name)] = value
    curvature = _bump(horizon, sample_time, 1e-4)
    controller.reset()
    controller._previous = {"steer_torque": 0.5, "torso_torque": 0.0, "pelvis_force": 0.0}
    move = controller.step(0.0, _measurement(plant, x, speed), Preview(controller.preview_times, curvature, speed))
    info = controller.last_info
    assert not info["fallback"] and info["saturated"] == [], info
    assert info["lane_slack_max"] < MPC_LANE_SLACK_ATOL
    expected = preview_lqr_input(plant, weights, sample_time, x, curvature, 0.5, horizon + 40)
    got = np.array([move[n] for n in CONTROLLED])
    assert abs(got[0] - expected[0]) <= MPC_PREVIEW_LQR_RTOL * abs(expected[0])
    assert np.max(np.abs(got - expected) / np.abs(expected)) <= MPC_PREVIEW_LQR_RTOL


@pytest.mark.parametrize("speed", [10.0, 20.0, 30.0])
def test_lane_change_respects_the_steer_torque_limit(family, speed, capsys):
    manoeuvre = lane_change(speed)
    limit = BINDING_STEER_LIMIT[speed]
    limits = {**DEFAULT_LIMITS, "steer_torque": InputLimit(-limit, limit, 600.0)}
    controller = design_mpc(family, speed, "medium", limits=limits, half_width=manoeuvre.path.half_width)
    run = simulate_linear(family.at(speed), controller, manoeuvre.path.curvature_at, manoeuvre.duration + 2.0)
    torque = run.signal("steer_torque")
    assert np.max(np.abs(torque)) <= limit + MPC_STEER_LIMIT_ATOL
    assert np.max(np.abs(np.diff(torque))) <= 600.0 * controller.sample_time + MPC_STEER_LIMIT_ATOL
    assert len(controller.log) == run.time.size  # one record per step
    metrics = run.metrics()
    lane = lane_violations(run.signal("lateral_error"), manoeuvre.path.half_width, controller.sample_time)
    excess = np.maximum(np.abs(run.signal("lateral_error")) - manoeuvre.path.half_width, 0.0)
    assert lane["max"] == pytest.approx(excess.max()) and lane["samples"] == np.count_nonzero(excess)
    stats = solve_statistics(controller.log)
    assert stats["fallbacks"] == 0
    assert metrics["steer_torque_peak"] > 0.99 * limit  # the limit binds
    with capsys.disabled():
        print(f"\nMPC lane change {speed:g} m/s, {limit:g} N m: RMS error {metrics['lateral_error_rms']:.4f} m, "
              f"max {metrics['lateral_error_max']:.4f} m, peak steer torque {metrics['steer_torque_peak']:.2f} N m, "
              f"peak roll {np.degrees(metrics['roll_peak']):.1f} deg, lane violation max {lane['max']:.3f} m "
              f"over {lane['duration']:.2f} s, median/max iterations {stats['iterations']['median']:.0f}/"
              f"{stats['iterations']['max']:.0f}, fallbacks {stats['fallbacks']}")


def test_lane_violations_are_reported_with_their_size(family):
    """A lane the 15 N m limit cannot hold at 20 m/s (the unconstrained error peaks at 0.31 m): the
    soft lane keeps the QP feasible, the run completes and the violation is measured."""
    speed, half_width = 20.0, 0.25
    manoeuvre = lane_change(speed)
    controller = design_mpc(family, speed, "medium", limits=TIGHT_LIMITS, half_width=half_width)
    run = simulate_linear(family.at(speed), controller, manoeuvre.path.curvature_at, manoeuvre.duration)
    lane = lane_violations(run.signal("lateral_error"), half_width, controller.sample_time)
    assert lane["max"] > 0.0 and lane["duration"] > 0.0
    assert lane["max"] == pytest.approx(np.max(np.abs(run.signal("lateral_error"))) - half_width)
    predicted = [r["lane_slack_max"] for r in controller.log if not r["fallback"]]
    assert np.nanmax(predicted) > 0.0  # the QP saw and sized the violation ahead
    assert all(r["reason"] for r in controller.log if r["fallback"])  # any fallback says why


def _squeezed_lane(family, weights, settings, factor=0.9):
    """A QP whose lane is squeezed to ``factor`` of the unconstrained predicted error (20 m/s, the
    first bend in the preview, default limits), soft and hard (slack fixed at 0)."""
    speed, t = 20.0, 1.2
    plant = family.at(speed)
    manoeuvre = lane_change(speed)
    free = MPCController(family, weights, speed=speed, solver_settings=ACCURATE)
    times = free.preview_times
    preview = Preview(times, np.array([manoeuvre.path.curvature_at(speed * (t + tau)) for tau in times]), speed)
    measurement = _measurement(plant, np.zeros(len(plant.state_labels)), speed)
    free.step(t, measurement, preview)
    half_width = factor * np.max(np.abs(free.predicted()["states"][:, free.state_names.index("lateral_error")]))
    out = {}
    for kind in ("soft", "hard"):
        controller = MPCController(family, weights, speed=speed, half_width=half_width, solver_settings=settings)
        if kind == "hard":
            start, stop = controller._blocks["slack"]
            controller._lower[start:stop] = controller._upper[start:stop] = 0.0
        move = controller.step(t, measurement, preview)
        assert not controller.last_info["fallback"], (kind, controller.last_info)
        out[kind] = (controller, move)
    return half_width, out


def test_soft_lane_is_exact_when_the_hard_lane_is_feasible(family):
    """The exact L1 penalty: when the hard lane is feasible the soft QP's solution is the hard one's,
    no slack.  To 1e-7 with a quadratic slack term added (it leaves the solution unchanged where
    the slack is zero, and lets ADMM converge in ~2000 iterations)."""
    weights = dataclasses.replace(MPC_PRESETS["medium"], lane_quadratic=1e4)
    half_width, out = _squeezed_lane(family, weights, ACCURATE)
    (soft, soft_move), (hard, hard_move) = out["soft"], out["hard"]
    y = np.array(hard.solver._solver.solution.y)
    multipliers = np.concatenate([y[slice(*hard._blocks[b])] for b in ("lane_left", "lane_right")])
    assert 0 < np.max(np.abs(multipliers)) < weights.lane_penalty  # the lane binds; the penalty is exact
    prediction = soft.predicted()
    assert np.max(prediction["slack"]) < MPC_LANE_SLACK_ATOL
    errors = prediction["states"][1:, soft.state_names.index("lateral_error")]
    assert np.max(np.abs(errors)) <= half_width + MPC_LANE_SLACK_ATOL
    for name in CONTROLLED:
        assert soft_move[name] == pytest.approx(hard_move[name], rel=MPC_SPEED_UPDATE_RTOL, abs=1e-6)


def test_soft_lane_with_the_default_weights_and_settings(family):
    """The same with the presets (no quadratic term) at the controller's 1e-4 tolerance: the slack
    is zero to MPC_SOFT_LANE_ATOL and the first move close to the hard lane's."""
    half_width, out = _squeezed_lane(family, MPC_PRESETS["medium"], {"max_iter": 20000})
    (soft, soft_move), (hard, hard_move) = out["soft"], out["hard"]
    assert np.max(soft.predicted()["slack"]) < MPC_SOFT_LANE_ATOL
    assert soft_move["steer_torque"] == pytest.approx(hard_move["steer_torque"], rel=MPC_SOFT_LANE_MOVE_RTOL)


def _fallback_case(family):
    speed = 20.0
    plant = family.at(speed)
    controller = MPCController(family, "medium", speed=speed)
    x = np.zeros(len(plant.state_labels))
    x[plant.state_labels.index("lateral_error")] = 0.05
    curvature = _bump(controller.horizon, controller.sample_time, 1e-4)
    preview = Preview(controller.preview_times, curvature, speed)
    expected = preview_lqr_input(plant, controller.weights, controller.sample_time, x, curvature, 0.0,
                                 controller.horizon)
    return controller, _measurement(plant, x, speed), preview, expected


def test_failed_solve_falls_back_to_the_lqr(family, monkeypatch):
    controller, measurement, preview, expected = _fallback_case(family)
    failed = SimpleNamespace(x=np.full(controller.n_variables, np.nan), y=np.zeros(controller.n_constraints),
                             info=SimpleNamespace(status="primal infeasible", status_val=3, iter=25,
                                                  solve_time=1e-4, obj_val=np.nan))
    monkeypatch.setattr(controller.solver, "solve", lambda raise_error=None: failed)
    move = controller.step(0.0, measurement, preview)
    info = controller.last_info
    assert info["fallback"] and "primal infeasible" in info["reason"] and info["status"] == "primal infeasible"
    np.testing.assert_allclose([move[n] for n in CONTROLLED], expected, rtol=MPC_PREVIEW_LQR_RTOL)
    assert controller.log[-1] is info


def test_solver_exception_falls_back_without_raising(family, monkeypatch):
    controller, measurement, preview, expected = _fallback_case(family)

    def broken(raise_error=None):
        raise osqp.OSQPException(7)

    monkeypatch.setattr(controller.solver, "solve", broken)
    move = controller.step(0.0, measurement, preview)
    assert controller.last_info["fallback"] and "OSQPException" in controller.last_info["reason"]
    np.testing.assert_allclose([move[n] for n in CONTROLLED], expected, rtol=MPC_PREVIEW_LQR_RTOL)


def test_unconverged_solve_falls_back(family):
    """max_iter = 1 from a cold start (here: a state that saturates the steer torque)."""
    speed = 20.0
    plant = family.at(speed)
    controller = MPCController(family, "medium", speed=speed, limits=TIGHT_LIMITS,
                               solver_settings={"max_iter": 1})
    x = np.zeros(len(plant.state_labels))
    x[plant.state_labels.index("lateral_error")] = 1.0
    preview = Preview(controller.preview_times, np.zeros(controller.horizon), speed)
    move = controller.step(0.0, _measurement(plant, x, speed), preview)
    info = controller.last_info
    assert info["fallback"] and info["status"] == "maximum iterations reached" and info["iterations"] == 1
    lqr = controller.fallback_input(x, np.zeros(controller.horizon))
    assert move["steer_torque"] == pytest.approx(np.clip(lqr[0], -15.0, 15.0))
    # the next step solves again (and is warm started from scratch, not from the failed iterate)
    controller.solver.update_settings(max_iter=1000)
    controller.solver_settings["max_iter"] = 1000
    controller.step(0.02, _measurement(plant, x, speed), preview)
    assert not controller.last_info["fallback"]


def test_qp_is_set_up_once_over_speed_changes(family, monkeypatch):
    setups, updates = [], []
    original_setup, original_update = osqp.OSQP.setup, osqp.OSQP.update

    def counting_setup(self, *args, **kwargs):
        setups.append(args[0].nnz)
        return original_setup(self, *args, **kwargs)

    def counting_update(self, **kwargs):
        updates.append(sorted(kwargs))
        return original_update(self, **kwargs)

    monkeypatch.setattr(osqp.OSQP, "setup", counting_setup)
    monkeypatch.setattr(osqp.OSQP, "update", counting_update)
    controller = MPCController(family, "medium", speed=18.0)
    plant = family.at(18.0)
    manoeuvre = lane_change(20.0)
    labels = list(plant.input_labels)
    x, distance = np.zeros(len(plant.state_labels)), 0.0
    speeds = np.linspace(18.0, 22.0, 100)  # across two grid intervals (17.5-20-22.5), 2 s
    for k, speed in enumerate(speeds):  # a lane change while the speed rises
        t = k * controller.sample_time
        times = controller.preview_times
        curvature = np.array([manoeuvre.path.curvature_at(distance + speed * tau) for tau in times])
        move = controller.step(t, _measurement(plant, x, speed), Preview(times, curvature, speed))
        assert not controller.last_info["fallback"], controller.last_info
        discrete = family.discrete(speed, controller.sample_time)
        u = np.array([move.get(n, curvature[0]) for n in labels])
        x = np.asarray(discrete.A) @ x + np.asarray(discrete.B) @ u
        distance += speed * controller.sample_time
    assert len(setups) == 1 and controller.setup_count == 1
    matrix_updates = [u for u in updates if "Ax" in u]
    assert all(u == ["Ax", "Px"] for u in matrix_updates)
    assert sum(r["matrices_updated"] for r in controller.log) == len(matrix_updates) >= 30  # every 0.1 m/s
    vector_updates = [u for u in updates if "Ax" not in u]
    assert len(vector_updates) == len(speeds) and all(u == ["l", "q", "u"] for u in vector_updates)
    # the updated values are those of a QP built afresh at the last speed
    fresh = MPCController(family, "medium", speed=float(controller.model.speed), solver_settings=ACCURATE)
    again = MPCController(family, "medium", speed=18.0, solver_settings=ACCURATE)
    measurement = _measurement(plant, 0.1 * np.ones(len(x)), float(controller.model.speed))
    preview = Preview(controller.preview_times, _bump(controller.horizon, controller.sample_time, 1e-4),
                      float(controller.model.speed))
    a = fresh.step(0.0, measurement, preview)
    b = again.step(0.0, measurement, preview)  # moves its matrices from 18 m/s to the last speed
    assert again.last_info["matrices_updated"]
    for name in CONTROLLED:
        assert b[name] == pytest.approx(a[name], rel=MPC_SPEED_UPDATE_RTOL)


def test_design_mpc_from_a_model_and_the_checks(sport, family):
    single = design_mpc(sport, 20.0, "tight", horizon=30, sample_time=0.04)
    assert single.family is None and single.horizon == 30
    np.testing.assert_allclose(single.preview_times, 0.04 * np.arange(30))
    scheduled = design_mpc(sport, [15.0, 20.0, 25.0], "loose")
    assert scheduled.family is not None and scheduled.model.speed == 15.0
    assert MPCWeights.from_preset("medium") is MPC_PRESETS["medium"]
    with pytest.raises(DesignError, match="preset"):
        MPCWeights.from_preset("tightest")
    with pytest.raises(DesignError, match="not states"):
        MPCController(family, MPCWeights({"rol": 1.0}, MPC_PRESETS["medium"].input_weights))
    with pytest.raises(DesignError, match="positive weight"):
        MPCController(family, MPCWeights({"roll": 1.0}, {"steer_torque": 1.0}))
    with pytest.raises(DesignError, match="horizon"):
        MPCController(family, "medium", horizon=1)
    with pytest.raises(DesignError, match="lane_penalty"):
        MPCWeights(lane_penalty=0.0)
    with pytest.raises(DesignError, match="missing"):
        single.step(0.0, {"roll": 0.0, "speed": 20.0}, Preview(single.preview_times, np.zeros(30), 20.0))
