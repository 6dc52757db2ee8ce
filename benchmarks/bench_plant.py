"""Plant speed: right-hand side, a 10 s open-loop run, cold and warm builds.

Prints absolute times on this machine and ratios against baselines run in the
same process (casadi's virtual machine for the right-hand side, scipy
``solve_ivp`` on the uncompiled model for the run).  Targets (issue 3): RHS
median <= 10 us batched; 10 s run >= 20x faster than real time; cold build
<= 60 s, warm <= 2 s.

    python benchmarks/bench_plant.py
"""

import os
import statistics
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp


def _median_time(function, repeats=7):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    with tempfile.TemporaryDirectory() as cache:
        os.environ["PTWCTL_CACHE"] = cache
        from ptwctl.plant import ModelOptions, build_model, pulse, simulate, trim_straight
        start = time.perf_counter()
        model = build_model("sport")
        cold = time.perf_counter() - start
        start = time.perf_counter()
        build_model("sport")
        warm = time.perf_counter() - start
    plain = build_model("sport", compile=False)
    bench = build_model("benchmark-bicycle", ModelOptions(tyre="linear", relaxation=False, tyre_preload=True),
                        compile=False)
    print(f"model build (sport, MF tyres): cold {cold:.2f} s (target <= 60), warm {warm:.3f} s (target <= 2)")
    print(f"right-hand side nodes: sport MF {plain.rhs.n_instructions()}, "
          f"benchmark bicycle {bench.rhs.n_instructions()}")

    trim = trim_straight(model, 20.0)
    batch = 2000
    xs = np.tile(trim.state[:, None], (1, batch)) + 1e-3
    us = np.zeros((6, batch))
    ps = np.tile(model.default_parameters[:, None], (1, batch))
    compiled_map = model.rhs.map(batch)
    plain_map = plain.rhs.map(batch)
    compiled_map(xs, us, ps)
    t_compiled = _median_time(lambda: compiled_map(xs, us, ps)) / batch
    t_plain = _median_time(lambda: plain_map(xs, us, ps), repeats=3) / batch
    print(f"right-hand side, batched x{batch}: compiled {t_compiled * 1e6:.2f} us (target <= 10), "
          f"virtual machine {t_plain * 1e6:.2f} us, ratio {t_plain / t_compiled:.1f}x")

    drive = trim.value("drive_torque")
    inputs = {"steer_torque": pulse(5.0, 1.0, 0.2), "drive_torque": lambda t: drive}
    simulate(model, 0.1, trim.state, inputs)  # builds the RK4 step
    t_run = _median_time(lambda: simulate(model, 10.0, trim.state, inputs), repeats=3)
    steer = model.input_names.index("steer_torque")

    def scipy_run():
        def f(t, x):
            u = np.zeros(6)
            u[steer] = inputs["steer_torque"](t)
            u[3] = drive
            return np.array(plain.rhs(x, u, plain.default_parameters)).ravel()
        return solve_ivp(f, (0.0, 10.0), trim.state, rtol=1e-6, atol=1e-8, max_step=0.01)
    t_scipy = _median_time(scipy_run, repeats=1)
    print(f"10 s open-loop run at 20 m/s (RK4 1 ms, outputs at 100 Hz): {t_run:.3f} s wall, "
          f"{10.0 / t_run:.1f}x real time (target >= 20x); scipy solve_ivp on the uncompiled model "
          f"{t_scipy:.2f} s, ratio {t_scipy / t_run:.1f}x")


if __name__ == "__main__":
    main()
