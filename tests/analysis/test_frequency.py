"""Frequency responses and margins of named channels against closed forms."""

import control
import numpy as np
import pytest

from ptwctl.analysis.frequency import (DEFAULT_FREQUENCY_POINTS, DEFAULT_FREQUENCY_RANGE_HZ, FrequencyResponse,
                                       frequency_response, stability_margins)
from ptwctl.errors import ParameterError
from tests.tolerances import (FREQUENCY_CLOSED_FORM_RTOL, MARGIN_FROM_DATA_ATOL_DB, MARGIN_FROM_DATA_ATOL_DEG,
                              MARGIN_FROM_DATA_FREQUENCY_RTOL, MARGIN_POLY_RTOL)


def _siso(numerator, denominator):
    """A named SISO state-space model u -> y of a transfer function."""
    return control.ss(control.tf(numerator, denominator), inputs="u", outputs="y")


def _hz(omega):
    return np.atleast_1d(omega) / (2 * np.pi)


@pytest.mark.parametrize("omega", [0.1, 1.0, 10.0])
def test_first_order_lag(omega):
    """1/(s+1): |H| = 1/sqrt(1+w^2), arg H = -atan(w); 1/sqrt(2) and -45 deg at 1 rad/s."""
    response = frequency_response(_siso([1], [1, 1]), "u", "y", _hz(omega))
    assert response.magnitude[0] == pytest.approx(1 / np.sqrt(1 + omega**2), rel=FREQUENCY_CLOSED_FORM_RTOL)
    assert response.magnitude_db[0] == pytest.approx(-10 * np.log10(1 + omega**2), rel=FREQUENCY_CLOSED_FORM_RTOL)
    assert response.phase_deg[0] == pytest.approx(-np.degrees(np.arctan(omega)), rel=FREQUENCY_CLOSED_FORM_RTOL)
    assert response.frequencies_hz[0] * 2 * np.pi == pytest.approx(omega, rel=FREQUENCY_CLOSED_FORM_RTOL)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.5])
def test_second_order_resonance(zeta):
    """wn^2/(s^2 + 2 zeta wn s + wn^2) peaks at wn sqrt(1-2 zeta^2) with 1/(2 zeta sqrt(1-zeta^2))."""
    natural = 2 * np.pi * 3.0
    system = _siso([natural**2], [1, 2 * zeta * natural, natural**2])
    peak = natural * np.sqrt(1 - 2 * zeta**2)
    response = frequency_response(system, "u", "y", _hz([peak * (1 - 1e-3), peak, peak * (1 + 1e-3), natural]))
    assert response.magnitude[1] == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)),
                                                  rel=FREQUENCY_CLOSED_FORM_RTOL)
    assert response.magnitude[1] > response.magnitude[0] and response.magnitude[1] > response.magnitude[2]
    assert response.phase_deg[3] == pytest.approx(-90.0, rel=FREQUENCY_CLOSED_FORM_RTOL)


def test_phase_is_unwrapped_past_minus_180():
    """1/(s+1)^3 reaches -3 atan(w) ~ -268 deg at 100 rad/s without a 360-degree jump."""
    omega = np.logspace(-1, 2, 50)
    response = frequency_response(_siso([1], [1, 3, 3, 1]), "u", "y", _hz(omega))
    np.testing.assert_allclose(response.phase_deg, -3 * np.degrees(np.arctan(omega)), rtol=FREQUENCY_CLOSED_FORM_RTOL)


def test_two_frequencies_are_two_points_not_limits():
    # control.frequency_response would read a two-element list as (low, high) limits.
    response = frequency_response(_siso([1], [1, 1]), "u", "y", [0.1, 1.0])
    np.testing.assert_array_equal(response.frequencies_hz, [0.1, 1.0])
    assert response.response.shape == (2,)


def test_default_grid():
    response = frequency_response(_siso([1], [1, 1]), "u", "y")
    assert response.frequencies_hz.shape == response.response.shape == (DEFAULT_FREQUENCY_POINTS,)
    assert DEFAULT_FREQUENCY_RANGE_HZ == (0.1, 20.0) and DEFAULT_FREQUENCY_POINTS == 400
    assert response.frequencies_hz[0] == pytest.approx(0.1, rel=FREQUENCY_CLOSED_FORM_RTOL)
    assert response.frequencies_hz[-1] == pytest.approx(20.0, rel=FREQUENCY_CLOSED_FORM_RTOL)
    ratios = response.frequencies_hz[1:] / response.frequencies_hz[:-1]
    np.testing.assert_allclose(ratios, ratios[0], rtol=FREQUENCY_CLOSED_FORM_RTOL)


@pytest.fixture
def two_by_two():
    """y1 = 1/(s+1) u1 + 3/(s+2) u2, y2 = 5/(s+2) u2: every channel has its own closed form."""
    return control.ss([[-1.0, 0.0], [0.0, -2.0]], [[1.0, 0.0], [0.0, 1.0]], [[1.0, 3.0], [0.0, 5.0]],
                      np.zeros((2, 2)), inputs=["steer_torque", "torso_torque"], outputs=["roll", "steer"])


@pytest.mark.parametrize("input_name, output_name, gain, pole", [
    ("steer_torque", "roll", 1.0, 1.0), ("torso_torque", "roll", 3.0, 2.0), ("torso_torque", "steer", 5.0, 2.0)])
def test_channel_is_selected_by_name(two_by_two, input_name, output_name, gain, pole):
    omega = np.array([0.5, 2.0, 8.0])
    response = frequency_response(two_by_two, input_name, output_name, _hz(omega))
    assert (response.input_name, response.output_name) == (input_name, output_name)
    np.testing.assert_allclose(response.response, gain / (1j * omega + pole), rtol=FREQUENCY_CLOSED_FORM_RTOL)


def test_uncoupled_channel_is_zero(two_by_two):
    response = frequency_response(two_by_two, "steer_torque", "steer", [1.0])
    assert response.response[0] == 0 and response.magnitude_db[0] == -np.inf


@pytest.mark.parametrize("input_name, output_name, unknown, listed", [
    ("drive_torque", "roll", "input 'drive_torque'", "steer_torque, torso_torque"),
    ("steer_torque", "yaw_rate", "output 'yaw_rate'", "roll, steer")])
def test_unknown_signal_is_named(two_by_two, input_name, output_name, unknown, listed):
    with pytest.raises(ParameterError, match=unknown) as error:
        frequency_response(two_by_two, input_name, output_name)
    assert listed in str(error.value)


@pytest.mark.parametrize("grid", [[1.0, 0.5], [-1.0, 1.0], [[1.0, 2.0]], [], [1.0, np.nan]])
def test_bad_frequency_grid(two_by_two, grid):
    with pytest.raises(ParameterError, match="frequencies_hz"):
        frequency_response(two_by_two, "steer_torque", "roll", grid)


def _third_order_margins(gain):
    """K/(s(s+1)(s+2)): gain margin 20 log10(6/K) dB at sqrt(2) rad/s; |L| = 1 where
    x = w^2 solves x^3 + 5x^2 + 4x - K^2 = 0, and there PM = 90 - atan(w) - atan(w/2) deg."""
    roots = np.roots([1, 5, 4, -gain**2])
    x = roots[(np.abs(roots.imag) < 1e-12 * np.abs(roots)) & (roots.real > 0)].real[0]
    crossover = np.sqrt(x)
    phase_margin = 90 - np.degrees(np.arctan(crossover) + np.arctan(crossover / 2))
    return 20 * np.log10(6 / gain), phase_margin, np.sqrt(2) / (2 * np.pi), crossover / (2 * np.pi)


@pytest.mark.parametrize("gain", [1.0, 2.0, 4.0, 10.0])  # K = 10 > 6: negative margins, unstable loop
def test_margins_of_a_system(gain):
    margins = stability_margins(_siso([gain], [1, 3, 2, 0]))
    expected = _third_order_margins(gain)
    found = (margins.gain_margin_db, margins.phase_margin_deg, margins.phase_crossover_hz, margins.gain_crossover_hz)
    assert found == pytest.approx(expected, rel=MARGIN_POLY_RTOL)
    if gain == 2.0:
        assert margins.gain_margin_db == pytest.approx(20 * np.log10(3), rel=MARGIN_POLY_RTOL)


@pytest.mark.parametrize("gain", [1.0, 2.0, 4.0, 10.0])
def test_margins_of_a_response(gain):
    system = _siso([gain], [1, 3, 2, 0])
    margins = stability_margins(frequency_response(system, "u", "y", np.logspace(-2, 1, 400)))
    gain_margin_db, phase_margin_deg, phase_crossover_hz, gain_crossover_hz = _third_order_margins(gain)
    assert margins.gain_margin_db == pytest.approx(gain_margin_db, abs=MARGIN_FROM_DATA_ATOL_DB)
    assert margins.phase_margin_deg == pytest.approx(phase_margin_deg, abs=MARGIN_FROM_DATA_ATOL_DEG)
    assert margins.phase_crossover_hz == pytest.approx(phase_crossover_hz, rel=MARGIN_FROM_DATA_FREQUENCY_RTOL)
    assert margins.gain_crossover_hz == pytest.approx(gain_crossover_hz, rel=MARGIN_FROM_DATA_FREQUENCY_RTOL)


def test_margins_that_do_not_apply():
    # 10/(s+1): |L| = 1 at sqrt(99) rad/s, but the phase never reaches -180 deg.
    margins = stability_margins(_siso([10], [1, 1]))
    assert margins.gain_margin_db is None and margins.phase_crossover_hz is None
    assert margins.phase_margin_deg == pytest.approx(180 - np.degrees(np.arctan(np.sqrt(99))), rel=MARGIN_POLY_RTOL)
    assert margins.gain_crossover_hz == pytest.approx(np.sqrt(99) / (2 * np.pi), rel=MARGIN_POLY_RTOL)
    # 0.5/(s+1): |L| < 1 everywhere and no phase crossover: nothing applies.
    assert stability_margins(_siso([0.5], [1, 1])) == stability_margins(
        frequency_response(_siso([0.5], [1, 1]), "u", "y"))
    assert all(value is None for value in vars(stability_margins(_siso([0.5], [1, 1]))).values())


def test_crossovers_below_the_floor_are_static_gain():
    # 10/(s+1) crosses |L| = 1 at sqrt(99)/(2 pi) = 1.58 Hz: reported above a 1 Hz floor, not above 2 Hz.
    assert stability_margins(_siso([10], [1, 1]), min_frequency_hz=1.0).phase_margin_deg is not None
    assert stability_margins(_siso([10], [1, 1]), min_frequency_hz=2.0).phase_margin_deg is None


def test_margins_of_a_named_channel(two_by_two):
    # torso_torque -> steer is 5/(s+2): |L| = 1 at sqrt(21) rad/s.
    margins = stability_margins(two_by_two, "torso_torque", "steer")
    assert margins.gain_crossover_hz == pytest.approx(np.sqrt(21) / (2 * np.pi), rel=MARGIN_POLY_RTOL)
    with pytest.raises(ParameterError, match="input_name and output_name: required"):
        stability_margins(two_by_two)
    with pytest.raises(ParameterError, match="output 'yaw'"):
        stability_margins(two_by_two, "torso_torque", "yaw")
    response = frequency_response(two_by_two, "torso_torque", "steer")
    with pytest.raises(ParameterError, match="input_name 'steer_torque'"):
        stability_margins(response, "steer_torque", "steer")
    assert isinstance(response, FrequencyResponse)
