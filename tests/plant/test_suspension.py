"""Tests of ptwctl.plant.suspension: force laws, smoothing, potential, linkage."""

import math

import casadi
import numpy as np
import pytest
from scipy.integrate import quad

from ptwctl.errors import ParameterError
from ptwctl.plant.suspension import (
    Smoothing,
    damper_force,
    end_stop_force,
    linkage_ratio,
    rear_potential,
    shock_travel,
    spring_force,
    suspension_force,
    suspension_potential,
    swing_arm_torque,
    wheel_rate,
)
from tests.tolerances import (
    SUSPENSION_CLOSED_FORM_RTOL,
    SUSPENSION_FAR_FIELD_RTOL,
    SUSPENSION_POTENTIAL_RTOL,
    SUSPENSION_SYMBOLIC_RTOL,
    SUSPENSION_TAIL_ROUNDING,
    WHEEL_RATE_SOURCE_RTOL,
)

PHI_0 = 1.0 / math.sqrt(2.0 * math.pi)  # standard normal density at 0
MAX_U_TAIL = 0.17  # max over u of u·Φ(−u) is 0.16997 (at u = 0.752)

# SEL04 front fork (parameter_sets.md §2.6): MS `c`, `d`, FrontFramePreload,
# dmax/dmin and the elasto-gap stops.
SEL04_FORK = {
    "stiffness": 25_000.0,
    "progression": 0.0,
    "preload": 882.1265,
    "damping_compression": 2_134.0,
    "damping_extension": 2_134.0,
    "travel_limits": (-0.03, 0.07),
    "stop_stiffness": 1e5,
    "stop_damping": 1e4,
}
PROGRESSIVE_FORK = {**SEL04_FORK, "progression": 5.0}
ASYMMETRIC_FORK = {**SEL04_FORK, "damping_compression": 9_600.0, "damping_extension": 13_700.0}
# SEL04 rear shock at the unit: spring 58 570 N/m, bump/rebound 9 600 / 13 700
# N s/m, the static preload 2 006 N (§2.6 [DER]); stops: the AS wheel stops
# (-0.04, +0.09) m divided by the motion ratio 1.81, ML's stiff rear elasto-gap.
SEL04_REAR = {
    "stiffness": 58_570.0,
    "progression": 0.0,
    "preload": 2_006.0,
    "damping_compression": 9_600.0,
    "damping_extension": 13_700.0,
    "travel_limits": (-0.04 / 1.81, 0.09 / 1.81),
    "stop_stiffness": 1e6,
    "stop_damping": 1e5,
}
SEL04_ETA0 = 0.5527 / 1.81  # m/rad: arm 0.5527 m over motion ratio 1.81
RISING_RATE = (SEL04_ETA0, 0.08, -0.3)  # an illustrative rising-rate linkage
LAWS = {"sel04": SEL04_FORK, "progressive": PROGRESSIVE_FORK,
        "asymmetric": ASYMMETRIC_FORK, "rear": SEL04_REAR}
WIDTHS = [1e-3, 1e-4, 1e-5]


@pytest.fixture
def sel04_fork():
    return dict(SEL04_FORK)


@pytest.fixture(params=list(LAWS))
def law(request):
    return dict(LAWS[request.param])


def paper_law(travel, rate, law):
    """The paper's eqs. 1-3 in its own variables: stroke s = -x, α_p = -α."""
    s, s_dot, alpha_p = -travel, -rate, -law["progression"]
    s_min, s_max = -law["travel_limits"][1], -law["travel_limits"][0]
    k_stop, c_stop = law["stop_stiffness"], law["stop_damping"]
    force = law["preload"] - law["stiffness"] * (1.0 + alpha_p * s) * s  # eq. 3
    if s_dot < 0:  # eq. 2
        force += -law["damping_compression"] * s_dot
    else:
        force += -law["damping_extension"] * s_dot
    if s < s_min:  # eq. 1, bump stop
        force += -k_stop * (s - s_min) - c_stop * s_dot
    if s > s_max:  # rebound stop
        force += -k_stop * (s - s_max) - c_stop * s_dot
    return force


def derivative(expression_of, point):
    """d(expression)/d(argument) at `point`, by casadi AD on an SX symbol."""
    symbol = casadi.SX.sym("z")
    function = casadi.Function("f", [symbol], [casadi.jacobian(expression_of(symbol), symbol)])
    return float(function(point))


# --- closed forms and the exact law -------------------------------------------

@pytest.mark.parametrize("travel", [-0.05, -0.03, -0.01, 0.0, 0.02, 0.07, 0.1])
def test_spring_is_preload_plus_progressive_term(law, travel):
    expected = law["preload"] + law["stiffness"] * travel * (1.0 + law["progression"] * travel)
    assert spring_force(travel, law) == pytest.approx(expected, rel=SUSPENSION_CLOSED_FORM_RTOL)


def test_sel04_spring_at_design_gives_preload(sel04_fork):
    assert spring_force(0.0, sel04_fork) == 882.1265
    assert suspension_force(0.0, 0.0, sel04_fork) == pytest.approx(882.1265, rel=1e-15)
    # 1 cm of compression adds k·x = 250 N; progression α = 5 1/m adds k·α·x² = 12.5 N
    assert spring_force(0.01, sel04_fork) == pytest.approx(1132.1265, rel=SUSPENSION_CLOSED_FORM_RTOL)
    assert spring_force(0.01, PROGRESSIVE_FORK) == pytest.approx(1144.6265, rel=SUSPENSION_CLOSED_FORM_RTOL)


@pytest.mark.parametrize("travel", [-0.06, -0.031, -0.01, 0.0, 0.03, 0.069, 0.071, 0.12])
@pytest.mark.parametrize("rate", [-0.8, -0.02, 0.0, 0.03, 1.5])
def test_exact_law_is_the_papers_piecewise_law(law, travel, rate):
    force = suspension_force(travel, rate, law, Smoothing.exact())
    assert force == pytest.approx(paper_law(travel, rate, law), rel=SUSPENSION_CLOSED_FORM_RTOL)


@pytest.mark.parametrize("rate, expected", [(0.1, 960.0), (-0.1, -1370.0), (0.0, 0.0)])
def test_exact_asymmetric_damper(rate, expected):
    force = damper_force(rate, ASYMMETRIC_FORK, Smoothing.exact())
    assert force == pytest.approx(expected, rel=SUSPENSION_CLOSED_FORM_RTOL)


@pytest.mark.parametrize("travel, rate, expected", [
    (0.08, 0.0, 1e3),      # 1 cm into the bump stop: 1e5 N/m · 0.01 m
    (0.08, 0.1, 2e3),      # plus 1e4 N s/m · 0.1 m/s while in contact
    (-0.04, 0.0, -1e3),    # 1 cm into the rebound stop pulls back
    (-0.04, -0.1, -2e3),
    (0.05, 0.1, 0.0),      # inside the travel: no stop force, no stop damping
])
def test_exact_end_stops(sel04_fork, travel, rate, expected):
    force = end_stop_force(travel, rate, sel04_fork, Smoothing.exact())
    assert force == pytest.approx(expected, rel=SUSPENSION_CLOSED_FORM_RTOL)


# --- smoothing ------------------------------------------------------------------

@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("rate", [0.0, 0.1])
@pytest.mark.parametrize("offset", [1e-1, 1e-3, 1e-6])
def test_stop_force_is_c1_across_the_kink(law, width, rate, offset):
    smoothing = Smoothing(travel_width=width, rate_width=width)
    k_stop, c_stop = law["stop_stiffness"], law["stop_damping"]
    h = offset * width
    # |F''| <= 2·k·|α| + k_stop·φ(0)/w + c_stop·|ẋ|·max|φ'|/w², max|φ'| = φ(1) < 0.25
    second = (2 * abs(law["stiffness"] * law["progression"]) + k_stop * PHI_0 / width
              + c_stop * abs(rate) * 0.25 / width**2)
    for kink in law["travel_limits"]:
        force = lambda x: suspension_force(x, rate, law, smoothing)
        slope_above, slope_below = derivative(force, kink + h), derivative(force, kink - h)
        jump_in_slope = abs(slope_above - slope_below)
        assert jump_in_slope <= 2 * h * second + 1e-9 * k_stop
        # mean value theorem: |F(+h) − F(−h)| <= 2h·max|F'| <= 2h·(|F'(±h)| + h·max|F''|)
        first = max(abs(slope_above), abs(slope_below)) + h * second
        assert abs(force(kink + h) - force(kink - h)) <= 2 * h * first + 1e-12 * k_stop


@pytest.mark.parametrize("offset", [1e-1, 1e-3, 1e-6])
def test_damper_is_c1_across_zero_rate(offset):
    width = 1e-3
    smoothing = Smoothing(rate_width=width)
    asymmetry = ASYMMETRIC_FORK["damping_extension"] - ASYMMETRIC_FORK["damping_compression"]
    h = offset * width
    force = lambda v: damper_force(v, ASYMMETRIC_FORK, smoothing)
    jump_in_slope = abs(derivative(force, h) - derivative(force, -h))
    # |F''| = |c_c − c_e|·φ(u)·|2 − u²|/w <= 2·|c_c − c_e|·φ(0)/w
    assert jump_in_slope <= 2 * h * 2 * abs(asymmetry) * PHI_0 / width + 1e-12 * abs(asymmetry)
    assert abs(force(h) - force(-h)) <= 2 * h * ASYMMETRIC_FORK["damping_extension"]


def test_exact_law_has_the_kinks_the_smoothing_removes(sel04_fork):
    exact, h = Smoothing.exact(), 1e-9
    stop = lambda x: suspension_force(x, 0.0, sel04_fork, exact)
    upper = sel04_fork["travel_limits"][1]
    assert derivative(stop, upper + h) - derivative(stop, upper - h) == pytest.approx(1e5)
    damper = lambda v: damper_force(v, ASYMMETRIC_FORK, exact)
    assert derivative(damper, h) - derivative(damper, -h) == pytest.approx(9_600.0 - 13_700.0)


@pytest.mark.parametrize("width", WIDTHS)
def test_smoothed_stops_converge_within_half_width(law, width):
    lower, upper = law["travel_limits"]
    k_stop = law["stop_stiffness"]
    travels = np.concatenate([np.linspace(lower - 0.02, upper + 0.02, 401),
                              upper + width * np.linspace(-6, 6, 121),
                              lower + width * np.linspace(-6, 6, 121)])
    errors = [end_stop_force(x, 0.0, law, Smoothing(travel_width=width))
              - end_stop_force(x, 0.0, law, Smoothing.exact()) for x in travels]
    slack = SUSPENSION_TAIL_ROUNDING * k_stop * np.abs(travels)
    assert np.all(np.abs(errors) <= k_stop * width / 2 + slack)
    # the largest error is the leak at the kink, k_stop·w·φ(0) ≈ 0.40·k_stop·w
    assert max(np.abs(errors)) == pytest.approx(k_stop * width * PHI_0, rel=1e-6)


@pytest.mark.parametrize("distance_in_widths", [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0])
def test_stop_leak_inside_the_travel_is_bounded(sel04_fork, distance_in_widths):
    width, u = 1e-3, distance_in_widths
    smoothing = Smoothing(travel_width=width)
    lower, upper = sel04_fork["travel_limits"]
    k_stop = sel04_fork["stop_stiffness"]
    bound = k_stop * width * PHI_0 * math.exp(-u * u / 2) / (1 + u * u)
    slack = SUSPENSION_TAIL_ROUNDING * k_stop * u * width
    bump_leak = end_stop_force(upper - u * width, 0.0, sel04_fork, smoothing)
    rebound_leak = -end_stop_force(lower + u * width, 0.0, sel04_fork, smoothing)
    for leak in (bump_leak, rebound_leak):
        assert -slack <= leak <= bound + slack


@pytest.mark.parametrize("width", WIDTHS)
def test_smoothed_damper_converges(width):
    smoothing = Smoothing(rate_width=width)
    c_c, c_e = ASYMMETRIC_FORK["damping_compression"], ASYMMETRIC_FORK["damping_extension"]
    rates = np.concatenate([np.linspace(-2.0, 2.0, 401), width * np.linspace(-8, 8, 161)])
    errors = np.array([damper_force(v, ASYMMETRIC_FORK, smoothing)
                       - damper_force(v, ASYMMETRIC_FORK, Smoothing.exact()) for v in rates])
    assert np.all(np.abs(errors) <= abs(c_c - c_e) * width)
    assert np.all(np.abs(errors) <= MAX_U_TAIL * abs(c_c - c_e) * width)
    assert damper_force(0.0, ASYMMETRIC_FORK, smoothing) == 0.0
    assert np.all(np.array([damper_force(v, ASYMMETRIC_FORK, smoothing) for v in rates]) * rates >= 0)


@pytest.mark.parametrize("width", WIDTHS)
def test_smoothed_law_equals_exact_far_from_kinks(law, width):
    smoothing = Smoothing(travel_width=width, rate_width=width)
    lower, upper = law["travel_limits"]
    far = 20 * width
    travels = [lower - 0.01, lower - far, lower + far, 0.0, upper - far, upper + far, upper + 0.02]
    rates = [-1.0, -far, far, 0.7]
    for x in travels:
        for v in rates:
            exact = suspension_force(x, v, law, Smoothing.exact())
            smooth = suspension_force(x, v, law, smoothing)
            assert smooth == pytest.approx(exact, rel=SUSPENSION_FAR_FIELD_RTOL)


# --- potential --------------------------------------------------------------------

@pytest.mark.parametrize("smoothing", [Smoothing(), Smoothing(1e-4, 1e-4), Smoothing.exact()],
                         ids=["w1e-3", "w1e-4", "exact"])
def test_potential_gradient_is_the_elastic_force(law, smoothing):
    lower, upper = law["travel_limits"]
    travels = np.concatenate([np.linspace(lower - 0.02, upper + 0.02, 241),
                              [lower, upper, lower + 1e-4, upper - 1e-4]])
    elastic = np.array([suspension_force(x, 0.0, law, smoothing) for x in travels])
    gradient = np.array([derivative(lambda x: suspension_potential(x, law, smoothing), x)
                         for x in travels])
    scale = np.max(np.abs(elastic))
    np.testing.assert_allclose(gradient, elastic, rtol=SUSPENSION_POTENTIAL_RTOL,
                               atol=SUSPENSION_POTENTIAL_RTOL * scale)
    assert suspension_potential(0.0, law, smoothing) == 0.0


@pytest.mark.parametrize("travel", [-0.045, -0.03, -0.01, 0.04, 0.07, 0.085])
def test_potential_is_the_integral_of_the_elastic_force(law, travel):
    smoothing = Smoothing()
    lower, upper = law["travel_limits"]
    integral, _ = quad(lambda x: suspension_force(x, 0.0, law, smoothing), 0.0, travel,
                       points=[p for p in (lower, upper) if min(0, travel) < p < max(0, travel)],
                       epsabs=0.0, epsrel=1e-12, limit=200)
    potential = suspension_potential(travel, law, smoothing)
    assert potential == pytest.approx(integral, rel=SUSPENSION_POTENTIAL_RTOL)


# --- rear linkage -------------------------------------------------------------------

@pytest.mark.parametrize("angle, angle_rate", [(-0.1, -0.5), (0.0, 0.2), (0.05, 1.0), (0.2, -0.3)])
def test_constant_ratio_linkage(angle, angle_rate):
    eta0 = 0.4
    assert linkage_ratio(angle, eta0) == eta0
    assert shock_travel(angle, (eta0,)) == pytest.approx(eta0 * angle, rel=SUSPENSION_CLOSED_FORM_RTOL)
    expected = -eta0 * suspension_force(eta0 * angle, eta0 * angle_rate, SEL04_REAR)
    torque = swing_arm_torque(angle, angle_rate, SEL04_REAR, [eta0])
    assert torque == pytest.approx(expected, rel=SUSPENSION_CLOSED_FORM_RTOL)


@pytest.mark.parametrize("angle", [-0.2, -0.05, 0.0, 0.1, 0.3])
def test_shock_travel_derivative_is_the_linkage_ratio(angle):
    eta0, eta1, eta2 = RISING_RATE
    assert linkage_ratio(angle, RISING_RATE) == pytest.approx(
        eta0 + eta1 * angle + eta2 * angle**2, rel=SUSPENSION_CLOSED_FORM_RTOL)
    assert shock_travel(angle, RISING_RATE) == pytest.approx(
        eta0 * angle + eta1 * angle**2 / 2 + eta2 * angle**3 / 3, rel=SUSPENSION_CLOSED_FORM_RTOL,
        abs=1e-300)
    slope = derivative(lambda b: shock_travel(b, RISING_RATE), angle)
    assert slope == pytest.approx(linkage_ratio(angle, RISING_RATE), rel=SUSPENSION_CLOSED_FORM_RTOL)


def test_sl2001_strut_wheel_rate_equals_shock_rate():
    strut = {**SEL04_FORK, "stiffness": 25_700.0}
    assert wheel_rate(strut, (0.4,), arm_length=0.4) == pytest.approx(
        25_700.0, rel=SUSPENSION_CLOSED_FORM_RTOL)


def test_sel04_wheel_rate():
    rate = wheel_rate(SEL04_REAR, (SEL04_ETA0,), arm_length=0.5527)
    assert rate == pytest.approx(58_570.0 / 1.81**2, rel=SUSPENSION_CLOSED_FORM_RTOL)
    assert round(rate) == 17_878
    assert rate == pytest.approx(17_950.0, rel=WHEEL_RATE_SOURCE_RTOL)


@pytest.mark.parametrize("ratio", [(SEL04_ETA0,), RISING_RATE], ids=["constant", "rising"])
@pytest.mark.parametrize("smoothing", [Smoothing(), Smoothing.exact()], ids=["smooth", "exact"])
def test_rear_potential_gradient_is_minus_elastic_torque(ratio, smoothing):
    angles = np.linspace(-0.12, 0.22, 137)  # covers both shock stops
    lower, upper = SEL04_REAR["travel_limits"]
    travels = [shock_travel(b, ratio) for b in angles]
    assert min(travels) < lower and max(travels) > upper
    torque = np.array([swing_arm_torque(b, 0.0, SEL04_REAR, ratio, smoothing) for b in angles])
    gradient = np.array([derivative(lambda b: rear_potential(b, SEL04_REAR, ratio, smoothing), b)
                         for b in angles])
    np.testing.assert_allclose(gradient, -torque, rtol=SUSPENSION_POTENTIAL_RTOL,
                               atol=SUSPENSION_POTENTIAL_RTOL * np.max(np.abs(torque)))
    assert rear_potential(0.0, SEL04_REAR, ratio, smoothing) == 0.0


def test_torque_opposes_compression():
    assert swing_arm_torque(0.0, 0.0, SEL04_REAR, RISING_RATE) == pytest.approx(
        -SEL04_ETA0 * 2_006.0, rel=SUSPENSION_CLOSED_FORM_RTOL)
    assert swing_arm_torque(0.0, 1.0, SEL04_REAR, RISING_RATE) < swing_arm_torque(
        0.0, 0.0, SEL04_REAR, RISING_RATE)


# --- symbolic use ---------------------------------------------------------------------

@pytest.mark.parametrize("symbol_type", [casadi.SX, casadi.MX], ids=["SX", "MX"])
@pytest.mark.parametrize("smoothing", [Smoothing(), Smoothing.exact()], ids=["smooth", "exact"])
def test_symbolic_function_matches_float_path(law, symbol_type, smoothing):
    x, v, b, b_dot = (symbol_type.sym(name) for name in ("x", "v", "b", "b_dot"))
    function = casadi.Function("suspension", [x, v, b, b_dot], [
        suspension_force(x, v, law, smoothing),
        suspension_potential(x, law, smoothing),
        swing_arm_torque(b, b_dot, law, RISING_RATE, smoothing),
        rear_potential(b, law, RISING_RATE, smoothing),
    ])
    for point in [(-0.05, -0.3, -0.1, -0.4), (0.0, 0.0, 0.0, 0.0), (0.0705, 2e-4, 0.2, 0.5),
                  (0.03, -1e-3, 0.05, 2.0)]:
        symbolic = [float(value) for value in function(*point)]
        numeric = [suspension_force(point[0], point[1], law, smoothing),
                   suspension_potential(point[0], law, smoothing),
                   swing_arm_torque(point[2], point[3], law, RISING_RATE, smoothing),
                   rear_potential(point[2], law, RISING_RATE, smoothing)]
        np.testing.assert_allclose(symbolic, [float(value) for value in numeric],
                                   rtol=SUSPENSION_SYMBOLIC_RTOL, atol=1e-300)


# --- input validation -------------------------------------------------------------------

def test_invalid_inputs_raise_parameter_error(sel04_fork):
    with pytest.raises(ParameterError, match="stop_damping"):
        spring_force(0.0, {key: value for key, value in sel04_fork.items() if key != "stop_damping"})
    with pytest.raises(ParameterError, match="travel_limits"):
        spring_force(0.0, {**sel04_fork, "travel_limits": (0.01, 0.07)})
    with pytest.raises(ParameterError, match="travel_width"):
        Smoothing(travel_width=-1e-3)
    with pytest.raises(ParameterError, match="ratio_coefficients"):
        linkage_ratio(0.0, ())
    assert Smoothing.exact() == Smoothing(0.0, 0.0)
