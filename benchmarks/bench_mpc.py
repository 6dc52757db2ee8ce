"""Per-step solve time of the OSQP MPC, and the same problem through do-mpc (casadi + Ipopt).

The run: the single lane change (3.5 m over 40 m) at 20 m/s, closed loop on the
full reduced plant (14 states, ZOH at 0.02 s), horizon N = 50, the "medium"
weights, the default constraints (steer torque 60 N m and 600 N m/s, roll 50 deg,
torso lean 30 deg, pelvis offset 0.15 m, soft lane 1.75 m), and again with a
binding 15 N m steer-torque limit.  Targets on this machine: median <= 1 ms and
p99 <= 5 ms per step, and >= 20x faster than do-mpc.

do-mpc gets the same problem: the plant augmented by the previous steer torque
(so the rate weight is a stage cost and the terminal cost the same DARE matrix),
the curvature over the horizon as a time-varying parameter, the same bounds, the
rate limit as a constraint on ``steer_torque - previous steer torque`` and the
lane as two soft nonlinear constraints with the same L1 penalty.

Usage::

    python benchmarks/bench_mpc.py [--steps N] [--no-do-mpc]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from ptwctl.design.base import DEFAULT_LIMITS, InputLimit  # noqa: E402
from ptwctl.design.linear_loop import simulate_linear  # noqa: E402
from ptwctl.design.mpc import MPCController, lane_violations, solve_statistics  # noqa: E402
from ptwctl.plant import build_model, plant_family  # noqa: E402
from ptwctl.validation.manoeuvres import lane_change  # noqa: E402

SPEED, HORIZON, SAMPLE_TIME, WEIGHTS = 20.0, 50, 0.02, "medium"
TIGHT = {**DEFAULT_LIMITS, "steer_torque": InputLimit(-15.0, 15.0, 600.0)}
INPUTS = ("steer_torque", "torso_torque", "pelvis_force")


def percentiles(values) -> str:
    values = np.asarray(values, float) * 1e3
    return (f"median {np.median(values):7.3f} ms   p99 {np.percentile(values, 99):7.3f} ms   "
            f"max {values.max():7.3f} ms")


def run_osqp(family, limits, label):
    manoeuvre = lane_change(SPEED)
    controller = MPCController(family, WEIGHTS, HORIZON, SAMPLE_TIME, limits=limits, speed=SPEED)
    run = simulate_linear(family.at(SPEED), controller, manoeuvre.path.curvature_at, manoeuvre.duration + 2.0)
    stats = solve_statistics(controller.log)
    solve = [r["solve_time"] for r in controller.log if not r["fallback"]]
    wall = [r["wall_time"] for r in controller.log]
    metrics = run.metrics()
    lane = lane_violations(run.signal("lateral_error"), controller.half_width, SAMPLE_TIME)
    print(f"\nOSQP MPC, {label}: {stats['steps']} steps, {stats['fallbacks']} fallbacks, "
          f"iterations median {stats['iterations']['median']:.0f} p99 {stats['iterations']['p99']:.0f} "
          f"max {stats['iterations']['max']:.0f}")
    print(f"  OSQP solve time   {percentiles(solve)}")
    print(f"  wall time / step  {percentiles(wall)}   (vector updates, warm start, solve, saturation)")
    print(f"  lateral error RMS {metrics['lateral_error_rms']:.4f} m, max {metrics['lateral_error_max']:.4f} m, "
          f"peak steer torque {metrics['steer_torque_peak']:.2f} N m, lane violation {lane['max']:.3f} m")
    median, p99 = np.median(wall), np.percentile(wall, 99)
    print(f"  targets: median <= 1 ms: {'PASS' if median <= 1e-3 else 'FAIL'} ({median * 1e3:.3f} ms wall); "
          f"p99 <= 5 ms: {'PASS' if p99 <= 5e-3 else 'FAIL'} ({p99 * 1e3:.3f} ms wall)")
    return controller, run, np.asarray(wall)


def do_mpc_controller(controller):
    """The OSQP controller's problem (plant, weights, horizon, constraints) for do-mpc."""
    import casadi
    import do_mpc

    model_data = controller.model
    nz, nu = model_data.a.shape[0], len(INPUTS)
    model = do_mpc.model.Model("discrete", "SX")
    z = model.set_variable("_x", "z", shape=(nz, 1))
    u = model.set_variable("_u", "u", shape=(nu, 1))
    kappa = model.set_variable("_tvp", "kappa")
    a, b, e = (casadi.DM(m) for m in (model_data.a, model_data.b, model_data.e.reshape(-1, 1)))
    model.set_rhs("z", a @ z + b @ u + e * kappa)
    model.setup()

    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = controller.horizon
    mpc.settings.t_step = controller.sample_time
    mpc.settings.store_full_solution = False
    mpc.settings.supress_ipopt_output()
    nx = nz - 1
    q = casadi.DM(np.diag(np.diag(controller.q_matrix)))
    r = casadi.DM(controller.r_matrix)
    rho = controller._rho
    x, tau_prev = z[:nx], z[nx]
    lterm = x.T @ q @ x + u.T @ r @ u + rho * (u[0] - tau_prev) ** 2
    mterm = z.T @ casadi.DM(model_data.terminal) @ z
    mpc.set_objective(lterm=lterm, mterm=mterm)
    mpc.set_rterm(u=np.zeros(nu))  # the rate weight is in the stage cost (previous torque as a state)
    for j, name in enumerate(INPUTS):
        limit = controller.limits[name]
        mpc.bounds["lower", "_u", "u", j] = limit.minimum
        mpc.bounds["upper", "_u", "u", j] = limit.maximum
    for name, bound in controller.state_limits.items():
        i = controller.state_names.index(name)
        mpc.bounds["lower", "_x", "z", i] = -bound
        mpc.bounds["upper", "_x", "z", i] = bound
    step = controller.limits["steer_torque"].rate * controller.sample_time
    mpc.set_nl_cons("rate_up", u[0] - tau_prev, ub=step)
    mpc.set_nl_cons("rate_down", tau_prev - u[0], ub=step)
    e_index = controller.state_names.index("lateral_error")
    penalty = controller.weights.lane_penalty
    mpc.set_nl_cons("lane_left", z[e_index], ub=controller.half_width, soft_constraint=True,
                    penalty_term_cons=penalty)
    mpc.set_nl_cons("lane_right", -z[e_index], ub=controller.half_width, soft_constraint=True,
                    penalty_term_cons=penalty)
    template = mpc.get_tvp_template()
    state = {"preview": np.zeros(controller.horizon + 1)}

    def tvp(t_now):
        for k in range(controller.horizon + 1):
            template["_tvp", k, "kappa"] = state["preview"][min(k, controller.horizon - 1)]
        return template

    mpc.set_tvp_fun(tvp)
    mpc.setup()
    return mpc, state


def run_do_mpc(family, osqp_controller, steps, label):
    manoeuvre = lane_change(SPEED)
    mpc, state = do_mpc_controller(osqp_controller)
    discrete = family.discrete(SPEED, SAMPLE_TIME)
    labels = list(discrete.input_labels)
    a, b = np.asarray(discrete.A), np.asarray(discrete.B)
    limits = osqp_controller.limits
    x = np.zeros(a.shape[0])
    previous = 0.0
    mpc.x0 = np.append(x, previous)
    mpc.set_initial_guess()
    times, steer = [], []
    for k in range(steps):
        t = k * SAMPLE_TIME
        s = SPEED * t
        state["preview"] = np.array([manoeuvre.path.curvature_at(s + SPEED * tau)
                                     for tau in osqp_controller.preview_times])
        started = time.perf_counter()
        u = np.asarray(mpc.make_step(np.append(x, previous))).ravel()
        times.append(time.perf_counter() - started)
        for j, name in enumerate(INPUTS):
            u[j] = np.clip(u[j], limits[name].minimum, limits[name].maximum)
        full = np.zeros(len(labels))
        full[[labels.index(n) for n in INPUTS]] = u
        full[labels.index("path_curvature")] = manoeuvre.path.curvature_at(s)
        x = a @ x + b @ full
        previous = u[0]
        steer.append(u[0])
    print(f"\ndo-mpc (casadi {__import__('casadi').__version__}, Ipopt, discrete model), {label}: {steps} steps")
    print(f"  wall time / step  {percentiles(times)}   (make_step)")
    return np.asarray(times), np.asarray(steer)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None, help="do-mpc steps (default: the whole run)")
    parser.add_argument("--no-do-mpc", action="store_true", help="skip the do-mpc comparison")
    args = parser.parse_args(argv)
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
          f"osqp {__import__('osqp').__version__}")
    model = build_model("sport")
    family = plant_family(model, np.arange(5.0, 50.1, 2.5))
    results = {}
    for label, limits in (("default limits (60 N m)", None), ("steer torque limit 15 N m (binding)", TIGHT)):
        results[label] = run_osqp(family, limits, label)
    if args.no_do_mpc:
        return 0
    warnings.filterwarnings("ignore", module="do_mpc")  # the optional ONNX / opcua / PyTorch features
    warnings.filterwarnings("ignore", category=FutureWarning, module="casadi")
    try:
        import do_mpc  # noqa: F401
    except ImportError as error:
        print(f"\ndo-mpc is not installed ({error}); pip install do-mpc (the 'bench' extra) for the comparison")
        return 0
    print(f"\ndo-mpc {do_mpc.__version__}")
    for label, (controller, run, wall) in results.items():
        steps = run.time.size if args.steps is None else min(args.steps, run.time.size)
        times, steer = run_do_mpc(family, controller, steps, label)
        ours = run.signal("steer_torque")[:steps]
        print(f"  same problem: largest steer-torque difference along the run {np.max(np.abs(steer - ours)):.3f} N m "
              f"(peak {np.max(np.abs(ours)):.2f} N m)")
        ratio_median = np.median(times) / np.median(wall[:steps])
        ratio_p99 = np.percentile(times, 99) / np.percentile(wall[:steps], 99)
        print(f"  per-step time ratio do-mpc / OSQP MPC (wall): median {ratio_median:.0f}x, p99 {ratio_p99:.0f}x "
              f"(target >= 20x: {'PASS' if ratio_median >= 20 else 'FAIL'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
