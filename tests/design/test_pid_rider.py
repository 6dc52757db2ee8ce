"""The reference paper's PID virtual rider on the reduced (linear) plant."""

import math

import numpy as np
import pytest

from ptwctl.design.base import DEFAULT_LIMITS, InputLimit, Preview
from ptwctl.design.linear_loop import simulate_linear
from ptwctl.design.pid_rider import (DEFAULT_SCHEDULE, INITIAL_GAINS, MIN_DAMPING, MIN_DECAY_RATE, SHIPPED_COSTS,
                                     TRAINING_SEGMENTS, UNSTABLE_COST, PIDGains, PIDRider, PIDSchedule, _path_ahead,
                                     closed_loop_margins, closed_loop_matrix, closed_loop_stable, default_gains,
                                     default_pid, margin_penalty, pid_cost, training_road, tune_pid)
from ptwctl.errors import DesignError
from ptwctl.plant import reduced_plant
from ptwctl.validation.manoeuvres import MANOEUVRES, lane_change
from tests.tolerances import (PID_ANTI_WINDUP_FINAL_ERROR, PID_ANTI_WINDUP_RATIO, PID_CLOSED_LOOP_MATRIX_RTOL,
                              PID_DISTURBANCE_PEAK_RATIO, PID_LANE_CHANGE_FINAL_ERROR, PID_LANE_CHANGE_MAX_ERROR,
                              PID_LANE_CHANGE_RMS_ERROR, PID_MARGIN_RTOL, PID_RECOVERY_ROLL, PID_RECOVERY_TIME,
                              PID_SHIPPED_COST_RTOL, PID_STEADY_LATERAL_ATOL, PID_STEADY_LEAN_ATOL_DEG,
                              PID_TAIL_DECAY_RATIO, PID_WINDUP_RUNAWAY)

SPEEDS = [10.0, 20.0, 30.0]
ROLL = 2  # index of roll in the reduced plant's states (checked below)


@pytest.fixture(scope="module")
def plants(sport):
    """The reduced plant at each tuning speed."""
    return {v: reduced_plant(sport, v) for v in SPEEDS}


def _roll_disturbance(plant, controller, duration):
    x0 = np.zeros(len(plant.state_labels))
    assert plant.state_labels[ROLL] == "roll"
    x0[ROLL] = 0.05
    return simulate_linear(plant, controller, lambda s: 0.0, duration, x0=x0)


# -- stability ----------------------------------------------------------------------------
@pytest.mark.parametrize("speed", SPEEDS)
def test_shipped_gains_meet_the_tuning_margins(plants, speed):
    controller = default_pid(speed)
    assert closed_loop_stable(plants[speed], controller)
    decay, damping = closed_loop_margins(plants[speed], controller)
    assert decay >= MIN_DECAY_RATE * (1 - PID_MARGIN_RTOL)
    assert damping >= MIN_DAMPING * (1 - PID_MARGIN_RTOL)


@pytest.mark.parametrize("speed", SPEEDS)
def test_roll_disturbance_decays(plants, speed):
    run = _roll_disturbance(plants[speed], default_pid(speed), 25.0)
    roll = run.signal("roll")
    assert np.max(np.abs(roll)) <= PID_DISTURBANCE_PEAK_RATIO * 0.05
    assert np.max(np.abs(roll[run.time >= PID_RECOVERY_TIME])) < PID_RECOVERY_ROLL
    # the whole state keeps decaying
    late = np.max(np.abs(run.states[:, run.time >= 20.0]))
    earlier = np.max(np.abs(run.states[:, (run.time >= 10.0) & (run.time < 15.0)]))
    assert late < PID_TAIL_DECAY_RATIO * earlier


@pytest.mark.parametrize("speed", np.arange(10.0, 30.1, 2.5))
def test_scheduled_gains_are_stable_between_the_grid_speeds(sport, speed):
    assert closed_loop_stable(reduced_plant(sport, float(speed)), default_pid())


@pytest.mark.parametrize("speed", SPEEDS)
def test_the_papers_overall_sign_of_eq_7_is_unstable(plants, speed):
    class PaperSign(PIDRider):
        def _control(self, t, measurement, preview):
            command = super()._control(t, measurement, preview)
            command["steer_torque"] = -command["steer_torque"]
            return command

    assert closed_loop_stable(plants[speed], default_pid(speed))
    assert not closed_loop_stable(plants[speed], PaperSign(default_gains(speed)))


def test_closed_loop_matrix_reproduces_the_simulation(plants):
    plant = plants[20.0]
    controller = PIDRider(default_gains(20.0), limits={})
    run = _roll_disturbance(plant, controller, 3.0)
    closed = closed_loop_matrix(plant, controller)
    z = np.zeros(closed.shape[0])
    z[:len(plant.state_labels)] = run.states[:, 0]
    predicted = [z[:len(plant.state_labels)]]
    for _ in range(run.time.size - 1):
        z = closed @ z
        predicted.append(z[:len(plant.state_labels)])
    predicted = np.array(predicted).T
    assert np.max(np.abs(predicted - run.states)) <= PID_CLOSED_LOOP_MATRIX_RTOL * np.max(np.abs(run.states))


# -- lane change --------------------------------------------------------------------------
@pytest.mark.parametrize("speed", SPEEDS)
def test_lane_change(plants, speed, record_property):
    manoeuvre = lane_change(speed)
    run = simulate_linear(plants[speed], default_pid(speed), manoeuvre.path.curvature_at, manoeuvre.duration)
    metrics = run.metrics()
    for name, value in metrics.items():
        record_property(name, round(value, 4))
    assert metrics["lateral_error_max"] < PID_LANE_CHANGE_MAX_ERROR[speed]
    assert metrics["lateral_error_rms"] < PID_LANE_CHANGE_RMS_ERROR[speed]
    assert metrics["steer_torque_peak"] <= DEFAULT_LIMITS["steer_torque"].maximum + 1e-9
    # completes: back on the path 10 s after the manoeuvre's end
    settled = simulate_linear(plants[speed], default_pid(speed), manoeuvre.path.curvature_at,
                              manoeuvre.duration + 10.0)
    assert abs(settled.signal("lateral_error")[-1]) < PID_LANE_CHANGE_FINAL_ERROR[speed]


def test_scheduled_rider_equals_the_fixed_gains_at_a_grid_speed(plants):
    manoeuvre = lane_change(20.0)
    fixed = simulate_linear(plants[20.0], default_pid(20.0), manoeuvre.path.curvature_at, manoeuvre.duration)
    scheduled = simulate_linear(plants[20.0], default_pid(), manoeuvre.path.curvature_at, manoeuvre.duration)
    assert np.array_equal(fixed.states, scheduled.states)


# -- steady turn --------------------------------------------------------------------------
@pytest.mark.parametrize("speed", SPEEDS)
def test_steady_turn_lean_and_zero_lateral_error(plants, speed):
    curvature = 2.0 / speed ** 2  # 2 m/s^2 to the left
    run = simulate_linear(plants[speed], default_pid(speed), lambda s: curvature, 40.0)
    feed_forward = -math.atan(speed ** 2 * curvature / 9.81)
    lean = run.signal("roll")[-1]
    assert lean < 0  # into the (left) turn
    assert abs(math.degrees(lean - feed_forward)) < PID_STEADY_LEAN_ATOL_DEG
    assert abs(run.signal("lateral_error")[-1]) < PID_STEADY_LATERAL_ATOL
    assert abs(run.signal("heading_error")[-1]) < PID_STEADY_LATERAL_ATOL / (speed * default_gains(speed).preview_time)


def test_path_integral_removes_the_steady_error_a_p_only_layer_leaves(plants):
    speed, curvature = 20.0, 2.0 / 20.0 ** 2
    gains = default_gains(speed)
    with_integral = simulate_linear(plants[speed], PIDRider(gains), lambda s: curvature, 40.0)
    without = simulate_linear(plants[speed], PIDRider(gains.replace(path_ki=0.0)), lambda s: curvature, 40.0)
    assert abs(without.signal("lateral_error")[-1]) > 100 * abs(with_integral.signal("lateral_error")[-1])
    assert without.signal("lateral_error")[-1] < 0  # short of lean: drifts to the outside (right)


# -- tuning -------------------------------------------------------------------------------
def test_tune_pid_reduces_the_cost(plants):
    plant = plants[20.0]
    start = default_gains(20.0).replace(lean_kp=40.0, path_kp=0.1)
    tuning = tune_pid(plant, [20.0], initial=start, max_evaluations=40, restarts=0)
    assert tuning.costs[0] < tuning.initial_costs[0]
    assert tuning.evaluations[0] <= 40
    road = training_road(20.0)
    assert pid_cost(plant, tuning.schedule.gains[0], road.curvature_at, road.length / 20.0) == \
        pytest.approx(tuning.costs[0], rel=1e-12)
    assert pid_cost(plant, start, road.curvature_at, road.length / 20.0) == \
        pytest.approx(tuning.initial_costs[0], rel=1e-12)


def test_tune_pid_first_restores_the_margins_of_an_unstable_start(plants):
    plant = plants[10.0]
    assert not closed_loop_stable(plant, PIDRider(INITIAL_GAINS))
    tuning = tune_pid(plant, [10.0], max_evaluations=20, restarts=0)
    assert tuning.margin_evaluations[0] > 1
    tuned = PIDRider(tuning.schedule.gains[0])
    assert closed_loop_stable(plant, tuned)
    assert margin_penalty(plant, tuned) == 0.0  # the cost left is tracking and effort only
    assert tuning.initial_costs[0] > UNSTABLE_COST > tuning.costs[0]


@pytest.mark.parametrize("speed", SPEEDS)
def test_shipped_costs_are_those_of_the_shipped_gains(plants, speed):
    road = training_road(speed)
    cost = pid_cost(plants[speed], default_gains(speed), road.curvature_at, road.length / speed)
    assert cost == pytest.approx(SHIPPED_COSTS[speed], rel=PID_SHIPPED_COST_RTOL)


@pytest.mark.parametrize("speed", SPEEDS)
def test_training_road_is_none_of_the_comparison_manoeuvres(speed):
    road = training_road(speed)
    assert road.name not in MANOEUVRES
    lateral_acceleration = road.curvature * speed ** 2
    assert np.max(lateral_acceleration) == pytest.approx(max(a for _, a in TRAINING_SEGMENTS), rel=1e-9)
    assert np.min(lateral_acceleration) == pytest.approx(min(a for _, a in TRAINING_SEGMENTS), rel=1e-9)
    assert road.length / speed == pytest.approx(sum(d for d, _ in TRAINING_SEGMENTS), rel=1e-9)


# -- anti-windup and reset ----------------------------------------------------------------
class _Recording(PIDRider):
    """Records the lean integral at every sample."""

    def _reset(self):
        super()._reset()
        self.history = []

    def _control(self, t, measurement, preview):
        command = super()._control(t, measurement, preview)
        self.history.append(self.lean_integral)
        return command


@pytest.mark.parametrize("speed", [20.0, 30.0])
def test_anti_windup_keeps_the_integrator_bounded(plants, speed):
    limits = dict(DEFAULT_LIMITS)
    limits["steer_torque"] = InputLimit(-10.0, 10.0, 600.0)  # a quarter of the lane change's need
    manoeuvre = lane_change(speed)
    runs = {}
    for anti_windup in (True, False):
        controller = _Recording(default_gains(speed), limits=limits, anti_windup=anti_windup)
        run = simulate_linear(plants[speed], controller, manoeuvre.path.curvature_at, manoeuvre.duration + 5.0)
        runs[anti_windup] = (np.max(np.abs(controller.history)), abs(run.signal("lateral_error")[-1]))
    assert runs[True][0] < PID_ANTI_WINDUP_RATIO * runs[False][0]
    assert runs[True][1] < PID_ANTI_WINDUP_FINAL_ERROR
    assert runs[False][1] > PID_WINDUP_RUNAWAY


def test_reset_returns_to_the_initial_state(plants):
    plant = plants[20.0]
    manoeuvre = lane_change(20.0)
    reference = simulate_linear(plant, default_pid(20.0), manoeuvre.path.curvature_at, manoeuvre.duration)
    controller = default_pid(20.0)
    measurements = []
    for k in range(0, reference.time.size, 10):
        measurement = dict(zip(reference.state_names, reference.states[:, k]))
        measurement["speed"] = 20.0
        s = 20.0 * reference.time[k]
        curvature = np.array([manoeuvre.path.curvature_at(s + 20.0 * tau) for tau in controller.preview_times])
        measurements.append((reference.time[k], measurement, Preview(controller.preview_times, curvature, 20.0)))

    def replay():
        return [controller.step(t, m, p) for t, m, p in measurements]

    first = replay()
    assert controller.lean_integral != 0.0 and controller.path_integral != 0.0
    controller.reset()
    assert not np.any(controller.memory()) and controller.previous_path_error is None
    assert controller.last_info == {}
    assert replay() == first


# -- building blocks ----------------------------------------------------------------------
def test_path_ahead_equals_the_preview_offsets_cut_at_the_horizon():
    rng = np.random.default_rng(0)
    for _ in range(50):
        times = 0.05 * np.arange(rng.integers(2, 30))
        preview = Preview(times, rng.normal(0.0, 0.01, times.size), float(rng.uniform(5.0, 30.0)))
        horizon = float(rng.uniform(0.01, 1.2 * times[-1]))
        kappa = float(np.interp(horizon, times, preview.curvature))
        inside = times < horizon
        cut = Preview(np.append(times[inside], horizon), np.append(preview.curvature[inside], kappa), preview.speed)
        assert _path_ahead(preview, horizon) == pytest.approx((cut.lateral_offsets()[-1], kappa), rel=1e-12,
                                                             abs=1e-15)
    on_grid = _path_ahead(preview, float(times[1]))
    assert on_grid == pytest.approx((preview.lateral_offsets()[1], preview.curvature[1]), rel=1e-12, abs=1e-15)
    constant = Preview(times, np.full(times.size, 0.01), 20.0)
    for horizon in (0.13, 0.5158, 0.55):
        assert _path_ahead(constant, horizon)[0] == pytest.approx(0.5 * 0.01 * (20.0 * horizon) ** 2, rel=1e-12)


def test_schedule_interpolates_and_holds_the_end_gains():
    low, high = default_gains(10.0), default_gains(20.0)
    middle = DEFAULT_SCHEDULE.at(15.0)
    assert middle.lean_kp == pytest.approx(0.5 * (low.lean_kp + high.lean_kp))
    assert middle.preview_time == pytest.approx(0.5 * (low.preview_time + high.preview_time))
    assert DEFAULT_SCHEDULE.at(5.0) == low
    assert DEFAULT_SCHEDULE.at(40.0) == default_gains(30.0)
    rider = default_pid()
    assert rider.preview_times[0] == 0.0 and rider.preview_times[-1] >= max(g.preview_time for g in
                                                                             DEFAULT_SCHEDULE.gains)


def test_invalid_gains_are_refused():
    with pytest.raises(DesignError, match="lean_kp"):
        INITIAL_GAINS.replace(lean_kp=-1.0)
    with pytest.raises(DesignError, match="preview_time"):
        INITIAL_GAINS.replace(preview_time=0.0)
    with pytest.raises(DesignError, match="increasing"):
        PIDSchedule((20.0, 10.0), (INITIAL_GAINS, INITIAL_GAINS))
    with pytest.raises(DesignError, match="one PIDGains"):
        PIDSchedule((10.0, 20.0), (INITIAL_GAINS,))
    with pytest.raises(DesignError, match="parameters"):
        tune_pid(None, [20.0], parameters=("steer_gain",))


def test_gains_signs_follow_iso_8855(plants):
    """A rider short of the desired right lean applies positive (right-leaning) steer torque."""
    gains = PIDGains(lean_kp=100.0, lean_ki=0.0, lean_kd=0.0, torso_kp=0.0, torso_ki=0.0, torso_kd=0.0,
                     torso_weight=0.0, pelvis_kp=0.0, pelvis_ki=0.0, pelvis_kd=0.0, pelvis_weight=0.0,
                     preview_time=0.5, path_kp=0.1, path_ki=0.0, path_kd=0.0)
    rider = PIDRider(gains)
    measurement = dict.fromkeys(plants[20.0].state_labels, 0.0)
    measurement.update(speed=20.0, lateral_error=0.5)  # vehicle 0.5 m left of a straight path
    preview = Preview(rider.preview_times, np.zeros_like(rider.preview_times), 20.0)
    command = rider.step(0.0, measurement, preview)
    assert rider.last_info["desired_lean"] == pytest.approx(0.05)  # lean right, back to the path
    assert command["steer_torque"] == pytest.approx(5.0)
    # a left turn ahead: lean left (negative) by the feed-forward
    rider.reset()
    measurement["lateral_error"] = 0.0
    kappa = np.full_like(rider.preview_times, 0.01)
    rider.step(0.0, measurement, Preview(rider.preview_times, kappa, 20.0))
    assert rider.last_info["desired_lean"] == pytest.approx(-math.atan(20.0 ** 2 * 0.01 / 9.81))
