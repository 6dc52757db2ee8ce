"""Command-line commands of the plant stage: ``ptwctl simulate``."""

from __future__ import annotations

import io
import json
import math

import numpy as np

from ..errors import ParameterError

__all__ = ["add_plant_commands", "parse_input_spec"]

_SHAPES = {"pulse": ("amplitude", "start", "width"), "step": ("amplitude", "start"),
           "const": ("value",), "sine": ("amplitude", "frequency_hz")}


def parse_input_spec(text: str):
    """``NAME=SHAPE:ARGS`` -> (name, function of t).

    Shapes: ``pulse:AMP:T0:WIDTH``, ``step:AMP:T0``, ``const:VALUE``, ``sine:AMP:FREQ_HZ`` (SI units).
    """
    name, _, spec = text.partition("=")
    shape, *args = spec.split(":")
    if not name or shape not in _SHAPES or len(args) != len(_SHAPES[shape]):
        forms = ", ".join(f"{k}:{':'.join(a.upper() for a in v)}" for k, v in _SHAPES.items())
        raise ParameterError(f"--input {text!r}: write NAME=SHAPE:ARGS with SHAPE one of {forms}")
    try:
        values = [float(a) for a in args]
    except ValueError:
        raise ParameterError(f"--input {text!r}: the arguments must be numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise ParameterError(f"--input {text!r}: the arguments must be finite")
    if shape == "pulse":
        amp, t0, width = values
        return name, lambda t: amp if t0 <= t < t0 + width else 0.0
    if shape == "step":
        amp, t0 = values
        return name, lambda t: amp if t >= t0 else 0.0
    if shape == "const":
        return name, lambda t: values[0]
    amp, freq = values
    return name, lambda t: amp * math.sin(2 * math.pi * freq * t)


def _positive(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(text)
    return value


def _nonnegative(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(text)
    return value


def run_simulate(args) -> int:
    """``ptwctl simulate``: trim at the speed, run, write the result folder."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..params import echo_toml, load_parameters
    from ..results import write_result_folder
    from .model import ModelOptions, build_model
    from .plotting import plot_timeseries
    from .simulate import simulate
    from .trim import trim_straight

    params = load_parameters(args.vehicle)
    options = ModelOptions(tyre=args.tyre, relaxation=not args.no_relaxation)
    model = build_model(params, options)
    trim = trim_straight(model, args.speed)
    functions = dict(parse_input_spec(s) for s in args.input)
    for name in functions:
        if name not in model.input_names:
            raise ParameterError(f"--input {name}: unknown input; inputs: {', '.join(model.input_names)}")
    functions.setdefault("drive_torque", lambda t, d=trim.value("drive_torque"): d)
    x0 = trim.state.copy()
    x0[model.state_index("roll")] = math.radians(args.roll_deg)
    result = simulate(model, args.duration, x0, functions, sample_time=args.sample_time, method=args.method)
    names = ("time",) + result.output_names + result.input_names
    table = np.vstack([result.time, result.outputs, result.inputs]).T
    csv = io.StringIO()
    np.savetxt(csv, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    figure = plt.figure(figsize=(7, 7.5))
    axes = figure.subplots(4, 1, sharex=True)
    plot_timeseries(result, axes=axes)
    figure.tight_layout()
    png = io.BytesIO()
    figure.savefig(png, format="png", dpi=110)
    plt.close(figure)
    summary = {"vehicle": params.name, "speed_mps": args.speed, "duration_s": args.duration,
               "inputs": list(args.input), "compiled": model.compiled, **result.summary()}
    write_result_folder(args.out, {"timeseries.csv": csv.getvalue(), "summary.json": json.dumps(summary, indent=2),
                                   "params.toml": echo_toml(params), "plot.png": png.getvalue()}, force=args.force)
    print(f"{result.status} at t = {result.end_time:.3f} s; wrote {args.out}")
    return 0


def add_plant_commands(commands) -> None:
    """Register the plant's commands on the ``ptwctl`` sub-parser collection."""
    sim = commands.add_parser("simulate", help="open-loop run of the full nonlinear plant from straight running")
    sim.add_argument("--vehicle", default="sport", help="parameter set name or TOML file (default sport)")
    sim.add_argument("--speed", type=_nonnegative, required=True, help="initial straight-running speed [m/s]")
    sim.add_argument("--duration", type=_positive, required=True, help="simulated time [s]")
    sim.add_argument("--input", action="append", default=[], metavar="NAME=SHAPE:ARGS",
                     help="an input signal, e.g. steer_torque=pulse:5:1:0.2 (amplitude, start, width); "
                          "shapes pulse, step, const, sine; the drive torque defaults to the trim's")
    sim.add_argument("--roll-deg", type=float, default=0.0, help="initial roll perturbation [deg]")
    sim.add_argument("--tyre", choices=("mf", "linear"), default="mf", help="tyre force law")
    sim.add_argument("--no-relaxation", action="store_true", help="no tyre lag states")
    sim.add_argument("--method", choices=("rk4", "cvodes"), default="rk4", help="integrator")
    sim.add_argument("--sample-time", type=_positive, default=0.01, help="output interval [s]")
    sim.add_argument("--out", required=True, help="result folder (timeseries.csv, summary.json, params.toml, plot.png)")
    sim.add_argument("--force", action="store_true", help="replace an existing result folder")
    sim.set_defaults(handler=run_simulate)
