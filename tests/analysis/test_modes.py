"""Modal analysis: the Whipple benchmark limit (PLANT.md check 1), mode tracking and naming."""

import numpy as np
import pytest
from bicycleparameters.models import Meijaard2007Model
from bicycleparameters.parameter_sets import Meijaard2007ParameterSet

from ptwctl.analysis.modes import critical_speeds, eigen_sweep, track_modes
from ptwctl.params import MEIJAARD2007_TABLE1, from_meijaard2007, parse_parameters
from ptwctl.plant import ModelOptions, build_model
from tests.tolerances import WHIPPLE_CRITICAL_SPEED_ATOL, WHIPPLE_EIGENVALUE_RTOL

SPEEDS = np.arange(1.0, 11.0)
WHIPPLE = ModelOptions(tyre="linear", relaxation=False, tyre_preload=True)


def _oracle(speeds):
    parameters = Meijaard2007ParameterSet(dict(MEIJAARD2007_TABLE1, v=1.0), True)
    values, _ = Meijaard2007Model(parameters).calc_eigen(v=speeds)
    return values


def _whipple_roots(sweep):
    """Capsize, weave (Im > 0) and castering eigenvalues, shape (S, 3)."""
    return np.stack([sweep.eigenvalues[sweep.index(n)] for n in ("capsize", "weave", "castering")], axis=1)


@pytest.fixture(scope="module")
def benchmark_sweep(benchmark_model):
    return eigen_sweep(benchmark_model, SPEEDS)


def test_whipple_limit_matches_bicycleparameters(benchmark_sweep):
    ours = _whipple_roots(benchmark_sweep)
    oracle = _oracle(SPEEDS)
    for k in range(SPEEDS.size):
        for value in ours[k]:
            nearest = oracle[k][np.argmin(np.abs(oracle[k] - value))]
            assert abs(value - nearest) <= WHIPPLE_EIGENVALUE_RTOL * abs(nearest), (SPEEDS[k], value, nearest)
    # and each of the oracle's four roots is found (weave as a pair)
    for k in range(SPEEDS.size):
        for root in oracle[k]:
            candidates = np.concatenate([ours[k], np.conj(ours[k])])
            assert np.min(np.abs(candidates - root)) <= WHIPPLE_EIGENVALUE_RTOL * abs(root)


def test_whipple_critical_speeds(benchmark_model, benchmark_sweep):
    # Meijaard et al. 2007, Table 2(a)
    assert critical_speeds(benchmark_model, benchmark_sweep, "weave") == pytest.approx(
        [4.29238253634111], abs=WHIPPLE_CRITICAL_SPEED_ATOL)
    assert critical_speeds(benchmark_model, benchmark_sweep, "capsize") == pytest.approx(
        [6.02426201538837], abs=WHIPPLE_CRITICAL_SPEED_ATOL)


def test_whipple_error_falls_as_the_tyres_stiffen():
    from ptwctl.plant import linearize, trim
    speeds = np.array([2.0, 5.0, 8.0])
    oracle = _oracle(speeds)
    errors = []
    for stiffness in (1e3, 1e4, 1e5):
        model = build_model(parse_parameters(from_meijaard2007(slip_stiffness=stiffness)), WHIPPLE, compile=False)
        worst = 0.0
        for k, speed in enumerate(speeds):
            values = np.linalg.eigvals(linearize(model, trim(model, speed)).A)
            worst = max(worst, max(np.min(np.abs(values - root)) / abs(root) for root in oracle[k]))
        errors.append(worst)
    assert errors[0] > 5 * errors[1] > 25 * errors[2]  # the no-slip constraint is met to O(1/C)


@pytest.fixture(scope="module")
def sport_sweep(sport):
    return eigen_sweep(sport, np.linspace(10.0, 50.0, 17))


def test_sport_weave_and_wobble_families(sport_sweep):
    """PLANT.md check 7: weave below 5 Hz rising with speed, wobble at 6-10 Hz, capsize real."""
    weave = sport_sweep.frequency_hz[sport_sweep.index("weave")]
    wobble = sport_sweep.frequency_hz[sport_sweep.index("wobble")]
    assert np.all(weave < 5.0) and np.all(np.diff(weave) > 0)
    assert np.all((wobble > 6.0) & (wobble < 10.0))
    assert np.all(sport_sweep.imag[sport_sweep.index("capsize")] == 0)
    for name in sport_sweep.names:
        frequency = sport_sweep.frequency_hz[sport_sweep.index(name)]
        if name.startswith("weave"):
            assert np.nanmax(frequency) < 5.0
        if name.startswith("wobble"):
            assert np.nanmin(frequency[frequency > 0]) > 6.0


def test_sport_named_modes_present(sport_sweep):
    for name in ("capsize", "weave", "wobble", "frame twist", "bounce", "pitch", "front tyre lag",
                 "rear tyre lag"):
        assert name in sport_sweep.names


def test_tracking_survives_crossing_and_repeated_eigenvalues():
    """Two modes whose eigenvalues cross (and coincide once) keep their eigenvectors."""
    speeds = np.linspace(0.0, 2.0, 21)
    matrices = [np.diag([-1.0 - s, -3.0 + s, -10.0]) for s in speeds]  # cross at s = 1 (repeated root)
    names = ("roll_rate", "steer_rate", "yaw_rate")
    sweep = track_modes(speeds, matrices, names, [np.eye(3)] * speeds.size, names)
    first = [i for i in range(len(sweep.names)) if np.isclose(sweep.eigenvalues[i, 0], -1.0)][0]
    np.testing.assert_allclose(sweep.eigenvalues[first].real, -1.0 - speeds)
    assert np.all(np.isfinite(sweep.eigenvalues))


def test_tracking_handles_zero_eigenvalues():
    speeds = np.linspace(0.0, 1.0, 5)
    matrices = [np.array([[0.0, 1.0], [0.0, -s - 1.0]]) for s in speeds]
    names = ("roll", "roll_rate")
    sweep = track_modes(speeds, matrices, names, [np.eye(1)] * speeds.size, ("roll_rate",))
    assert len(sweep.names) == 2
    assert np.any(np.all(sweep.eigenvalues == 0, axis=1))
