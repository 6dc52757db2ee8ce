"""Tests of ptwctl.plant.tyre against the SEL04 closed forms (plant_anchors.md §2.3, §7)."""

import math

import casadi
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import minimize_scalar

from ptwctl.errors import ParameterError
from ptwctl.plant import tyre
from tests.tolerances import (TYRE_CLOSED_FORM_RTOL, TYRE_FINITE_DIFFERENCE_RTOL, TYRE_PEAK_RTOL,
                              TYRE_PRINTED_DIGIT_FRACTION, TYRE_ROUNDOFF_RTOL)

# SEL04 coefficients, Source B of plant_anchors.md §2.3 (Evangelou thesis tables, as transcribed
# in robertscholz22/autonomousim), which also settles the † cells; Fz0 = 1600 N for both tyres
# as §7 item 6 states. Longitudinal and combined-slip sets are shared except pDx1/pDx2.
COMMON = dict(nominal_load=1600.0, pCx1=1.6064, pEx1=0.0263, pEx2=0.27056, pEx3=-0.076882,
              pEx4=1.1268, pKx1=25.939, pKx2=-4.2327, pKx3=0.33686, pDy1=1.3, pDy2=0.0, pDy3=0.0,
              rBx1=13.476, rBx2=11.354, rCx1=1.1231, rBy1=7.7856, rBy2=8.1697, rBy3=-0.05914,
              rCy1=1.0533)
FRONT = dict(COMMON, pDx1=1.3806, pDx2=-0.041429, pCy1=0.83266, pEy1=-1.2556, pEy2=-3.2068,
             pEy4=-3.9975, pKy1=22.841, pKy2=2.1578, pKy3=2.5058, pKy4=-0.08088, pKy5=-0.22882,
             pCy2=0.86765, pKy6=0.69677, pKy7=-0.03077, pEy5=-15.815, qCz1=1.0917, qBz1=10.486,
             qBz2=-0.0011536, qBz5=-0.68973, qBz6=1.0411, qBz9=27.445, qBz10=-1.0792,
             qDz1=0.19796, qDz2=0.065629, qDz3=0.2199, qDz4=0.21866, qDz8=0.3682, qDz9=0.1218,
             qDz10=0.25439, qDz11=-0.17873, qEz1=-0.91586, qEz2=0.11625, qEz5=1.4387,
             qHz3=-0.0037886, qHz4=-0.01557, R0=0.06)
REAR = dict(COMMON, pDx1=1.3548, pDx2=-0.060295, pCy1=0.9, pEy1=-2.2227, pEy2=-1.669,
            pEy4=-4.288, pKy1=15.791, pKy2=1.6935, pKy3=1.4604, pKy4=0.669, pKy5=0.18708,
            pCy2=0.61397, pKy6=0.45512, pKy7=0.013293, pEy5=-19.99, qCz1=1.3153, qBz1=10.041,
            qBz2=-1.6065e-8, qBz5=-0.76784, qBz6=0.73422, qBz9=16.39, qBz10=-0.35549,
            qDz1=0.26331, qDz2=0.030987, qDz3=-0.62013, qDz4=0.98524, qDz8=0.50453,
            qDz9=0.36312, qDz10=-0.19168, qDz11=-0.40709, qEz1=-0.19924, qEz2=-0.017638,
            qEz5=3.6511, qHz3=-0.028448, qHz4=-0.0098618, R0=0.09)
TYRES = {"front": FRONT, "rear": REAR}
# Relaxation compliances (Source B signs: front b > 0).
COMPLIANCE = {"front": dict(a=8.633e-6, b=3.725e-8, c=8.389e-10),
              "rear": dict(a=9.694e-6, b=-1.333e-8, c=1.898e-9)}
FZ0 = 1600.0
STEP = 1e-6  # rad, central-difference step (see TYRE_FINITE_DIFFERENCE_RTOL)


def printed_atol(decimals):
    return TYRE_PRINTED_DIGIT_FRACTION * 10.0 ** (-decimals)


def test_keys_and_coefficient_sets_match():
    assert set(FRONT) == set(REAR) == set(tyre.MAGIC_FORMULA_KEYS)
    assert len(tyre.MAGIC_FORMULA_KEYS) == 55
    assert tyre.LINEAR_TYRE_KEYS == ("cornering", "camber", "aligning", "twisting", "longitudinal")


def test_missing_coefficient_is_a_parameter_error():
    partial = {k: v for k, v in FRONT.items() if k != "pKy1"}
    with pytest.raises(ParameterError, match="pKy1"):
        tyre.magic_formula(0.0, 0.0, 0.0, FZ0, partial)


@pytest.mark.parametrize("name, printed_k_alpha, printed_k_gamma, gamma_decimals",
                         [("front", 26704, 1114.8, 1), ("rear", 21487, 728, 0)])
def test_stiffness_closed_form_at_nominal_load(name, printed_k_alpha, printed_k_gamma,
                                               gamma_decimals):
    c = TYRES[name]
    # At Fz = Fz0 and gamma = 0: K_ya = pKy1*Fz0*sin(pKy2*atan(1/pKy3)), K_yg = pKy6*Fz0.
    k_alpha = c["pKy1"] * FZ0 * math.sin(c["pKy2"] * math.atan(1.0 / c["pKy3"]))
    k_gamma = c["pKy6"] * FZ0
    assert tyre.cornering_stiffness(FZ0, 0.0, c) == pytest.approx(k_alpha, rel=TYRE_CLOSED_FORM_RTOL)
    assert tyre.camber_stiffness(FZ0, c) == pytest.approx(k_gamma, rel=TYRE_CLOSED_FORM_RTOL)
    assert k_alpha == pytest.approx(printed_k_alpha, abs=printed_atol(0))
    assert k_gamma == pytest.approx(printed_k_gamma, abs=printed_atol(gamma_decimals))

    def lateral(alpha, gamma):
        return tyre.magic_formula(0.0, alpha, gamma, FZ0, c)[1]
    slope_alpha = (lateral(STEP, 0.0) - lateral(-STEP, 0.0)) / (2 * STEP)
    slope_gamma = (lateral(0.0, STEP) - lateral(0.0, -STEP)) / (2 * STEP)
    assert slope_alpha == pytest.approx(k_alpha, rel=TYRE_FINITE_DIFFERENCE_RTOL)
    assert slope_gamma == pytest.approx(k_gamma, rel=TYRE_FINITE_DIFFERENCE_RTOL)


@pytest.mark.parametrize("name, load, printed_k_alpha, printed_k_gamma",
                         [("front", 1100.0, 19961, 777), ("rear", 1100.0, 17131, 496),
                          ("front", 1600.0, 26704, 1115), ("rear", 1600.0, 21487, 728)])
def test_computed_table_stiffnesses(name, load, printed_k_alpha, printed_k_gamma):
    c = TYRES[name]
    assert tyre.cornering_stiffness(load, 0.0, c) == pytest.approx(printed_k_alpha, abs=printed_atol(0))
    assert tyre.camber_stiffness(load, c) == pytest.approx(printed_k_gamma, abs=printed_atol(0))


@pytest.mark.parametrize("name, load, printed_sigmas", [
    ("front", 1100.0, (0.172, 0.194, 0.251, 0.322)),
    ("rear", 1600.0, (0.208, 0.219, 0.296, 0.416)),
    ("rear", 1100.0, (0.166, 0.175, 0.236, 0.332)),
])
def test_relaxation_length_table(name, load, printed_sigmas):
    for speed, printed in zip((0.0, 20.0, 50.0, 75.0), printed_sigmas):
        sigma = tyre.relaxation_length(speed, load, TYRES[name], COMPLIANCE[name])
        assert sigma == pytest.approx(printed, abs=printed_atol(3))


@pytest.mark.parametrize("name", ["front", "rear"])
@pytest.mark.parametrize("friction", [1.0, 0.5])
def test_lateral_peak(name, friction):
    """The table's mu_y = 1.30 is D_y/Fz. With C_y < 1 (0.83266, 0.9) the curve
    sin(C_y*atan(x)) rises monotonically to its supremum D_y*sin(C_y*pi/2) as alpha grows."""
    c = TYRES[name]
    assert c["pCy1"] < 1.0
    alphas = np.linspace(0.0, math.pi / 2, 401)
    forces = np.array([tyre.magic_formula(0.0, a, 0.0, FZ0, c, friction)[1] for a in alphas])
    supremum = friction * 1.3 * FZ0 * math.sin(c["pCy1"] * math.pi / 2)
    assert np.all(np.diff(forces) > 0) and forces[-1] < supremum
    far = tyre.magic_formula(0.0, 1e10, 0.0, FZ0, c, friction)[1]
    assert far == pytest.approx(supremum, rel=TYRE_PEAK_RTOL)


@pytest.mark.parametrize("name", ["front", "rear"])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_longitudinal_peak_is_d_x(name, direction):
    """C_x = 1.6064 > 1, so the peak D_x = pDx1*Fz (at Fz0) is reached at a finite slip."""
    c = TYRES[name]
    result = minimize_scalar(lambda k: -direction * tyre.magic_formula(direction * k, 0.0, 0.0, FZ0, c)[0],
                             bounds=(0.0, 0.5), method="bounded", options={"xatol": 1e-10})
    assert -result.fun == pytest.approx(c["pDx1"] * FZ0, rel=TYRE_PEAK_RTOL)


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(["front", "rear"]), kappa=st.floats(-0.5, 0.5),
       alpha=st.floats(-0.5, 0.5), lean=st.sampled_from([1.0, -1.0]),
       load=st.floats(0.0, 4000.0), friction=st.floats(0.2, 1.2))
def test_bounded_at_60_degrees_camber(name, kappa, alpha, lean, load, friction):
    c = TYRES[name]
    fx, fy, mz = tyre.magic_formula(kappa, alpha, lean * math.radians(60), load, c, friction)
    dfz = (load - FZ0) / FZ0
    assert all(math.isfinite(v) for v in (fx, fy, mz))
    assert abs(fx) <= friction * (c["pDx1"] + c["pDx2"] * dfz) * load
    assert abs(fy) <= friction * c["pDy1"] * load


@pytest.mark.parametrize("name", ["front", "rear"])
@pytest.mark.parametrize("alpha, gamma", [(0.02, 0.0), (0.3, 0.0), (0.05, 0.2), (-0.1, 0.6),
                                          (0.0, 1.0), (0.4, -0.9)])
def test_odd_symmetry_in_slip_angle_and_camber(name, alpha, gamma):
    c = TYRES[name]
    _, fy, mz = tyre.magic_formula(0.0, alpha, gamma, FZ0, c)
    _, fy_mirror, mz_mirror = tyre.magic_formula(0.0, -alpha, -gamma, FZ0, c)
    assert fy_mirror == pytest.approx(-fy, abs=TYRE_ROUNDOFF_RTOL * FZ0)
    assert mz_mirror == pytest.approx(-mz, abs=TYRE_ROUNDOFF_RTOL * FZ0)
    # Combined slip breaks the mirror only through rBy3 (G_yk is centred at alpha = rBy3).
    centred = dict(c, rBy3=0.0)
    _, fy_k, mz_k = tyre.magic_formula(0.1, alpha, gamma, FZ0, centred)
    _, fy_k_mirror, mz_k_mirror = tyre.magic_formula(0.1, -alpha, -gamma, FZ0, centred)
    assert (fy_k_mirror, mz_k_mirror) == pytest.approx((-fy_k, -mz_k), abs=TYRE_ROUNDOFF_RTOL * FZ0)


@pytest.mark.parametrize("name", ["front", "rear"])
@pytest.mark.parametrize("kappa, alpha", [(0.01, 0.0), (0.08, 0.0), (0.3, 0.1)])
def test_longitudinal_force_odd_only_without_pex4(name, kappa, alpha):
    """E_x carries (1 - pEx4*sgn kappa): with pEx4 = 1.1268 the curvature differs between
    driving and braking (measured asymmetry), so the data are not odd in kappa; with
    pEx4 = 0 they are."""
    symmetric = dict(TYRES[name], pEx4=0.0)
    fx = tyre.magic_formula(kappa, alpha, 0.0, FZ0, symmetric)[0]
    assert tyre.magic_formula(-kappa, alpha, 0.0, FZ0, symmetric)[0] == pytest.approx(
        -fx, abs=TYRE_ROUNDOFF_RTOL * FZ0)
    if kappa > 0.05:
        fx_data = [tyre.magic_formula(s * kappa, alpha, 0.0, FZ0, TYRES[name])[0] for s in (1, -1)]
        assert abs(fx_data[0] + fx_data[1]) > TYRE_ROUNDOFF_RTOL * FZ0


@pytest.mark.parametrize("name", ["front", "rear"])
@pytest.mark.parametrize("load", [0.0, -50.0])
def test_zero_load_gives_exactly_zero(name, load):
    for kappa, alpha, gamma in [(0.0, 0.0, 0.0), (0.1, -0.2, 0.8), (-0.4, 0.5, -1.0)]:
        assert tyre.magic_formula(kappa, alpha, gamma, load, TYRES[name]) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("symbol", [casadi.SX, casadi.MX])
def test_symbolic_function_and_jacobian(symbol):
    inputs = [symbol.sym(n) for n in ("slip_ratio", "slip_angle", "camber", "normal_load")]
    outputs = casadi.vertcat(*tyre.magic_formula(*inputs, FRONT))
    forces = casadi.Function("tyre", inputs, [outputs, casadi.jacobian(outputs, casadi.vertcat(*inputs))])
    point = (0.05, 0.1, 0.7, 1300.0)
    value, _ = forces(*point)
    assert np.array(value).ravel() == pytest.approx(tyre.magic_formula(*point, FRONT),
                                                    abs=TYRE_ROUNDOFF_RTOL * FZ0)
    _, jacobian = forces(0.0, 0.0, 0.0, FZ0)
    jacobian = np.array(jacobian)
    assert np.all(np.isfinite(jacobian))
    assert jacobian[1, 1] == pytest.approx(tyre.cornering_stiffness(FZ0, 0.0, FRONT),
                                           rel=TYRE_CLOSED_FORM_RTOL)


def test_linear_tyre_closed_forms():
    c = dict(cornering=14.0, camber=0.9, aligning=-0.25, twisting=0.02, longitudinal=20.0)
    fx, fy, mz = tyre.linear_tyre(0.03, 0.02, -0.4, 1500.0, c)
    assert (fx, fy, mz) == pytest.approx((1500.0 * 20.0 * 0.03, 1500.0 * (14.0 * 0.02 - 0.9 * 0.4),
                                          1500.0 * (-0.25 * 0.02 - 0.02 * 0.4)),
                                         rel=TYRE_CLOSED_FORM_RTOL)
    assert tyre.linear_tyre(0.03, 0.02, -0.4, 0.0, c) == (0.0, 0.0, 0.0)


def test_smooth_sign():
    assert tyre.smooth_sign(0.0, 0.1) == 0.0
    assert tyre.smooth_sign(-1.0, 0.1) == pytest.approx(math.tanh(-10.0), rel=TYRE_CLOSED_FORM_RTOL)
