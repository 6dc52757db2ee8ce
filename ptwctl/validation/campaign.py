"""Robustness campaigns: parameter sweeps and Monte Carlo over closed-loop runs, on Dask.

A campaign spec (TOML) names a base vehicle, the parameters to vary by key
path (a grid of ``values`` or a ``distribution``), the controllers,
manoeuvres and speeds, the number of Monte Carlo ``samples`` and the
``seed``::

    vehicle = "sport"
    seed = 2024
    samples = 20
    controllers = ["lqr", "preview"]
    manoeuvres = ["lane_change"]
    speeds = [15.0, 20.0]

    [parameters."rider_upper_body.mass"]
    distribution = "normal"      # uniform (low, high) | normal (mean, std) | lognormal (mean, std)
    mean = 33.68
    std = 5.0
    min = 20.0                   # optional clipping bounds, any distribution
    max = 50.0

    [parameters."environment.road_friction"]
    values = [0.7, 1.0]          # a grid: every value with every sample

The parameter sets are the full-factorial product of the grids times the
``samples`` joint draws of the distributed parameters; every parameter set
is ridden with every controller, manoeuvre and speed.  Each parameter draws
from its own random stream, seeded by ``(seed, key path)``, so adding a
parameter or more samples leaves the earlier draws unchanged.  A case's id
is a hash of everything that determines its result (base vehicle values,
overrides, sample index, controller, manoeuvre, speed, loop options,
controller design grid), so it is stable across runs and machines.

Execution: cases are grouped into batches by parameter set, so a worker
builds each model and designs each controller once (kept in per-worker
caches; casadi objects never cross process boundaries: a batch carries the
plain parameter dict and the worker builds the model itself).  Each finished
batch is written by the client as one part file ``results/part-<batch>.csv``,
atomically (temporary file, then rename); the store is the union of the part
files.  ``resume`` skips every case whose id is in the store.  A failing case
records its status and message; a batch whose worker dies is rescheduled by
the scheduler, and a batch that keeps killing workers is split into single
cases, so that only the case at fault is recorded as ``worker lost``.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import hashlib
import io
import json
import math
import os
import socket
import sys
import threading
import time
import tomllib
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from ..errors import ParameterError, PtwctlError
from ..results import ResultExistsError, write_result_folder
from .controllers import CONTROLLER_NAMES, speed_grid
from .manoeuvres import MANOEUVRES, default_speed
from .metrics import METRIC_NAMES

__all__ = [
    "DISTRIBUTIONS", "CASE_STATUSES", "NONDETERMINISTIC_COLUMNS", "SUMMARY_QUANTILES",
    "ParameterSpec", "CampaignSpec", "Case", "Batch", "load_campaign_spec", "parse_campaign_spec",
    "generate_cases", "plan_batches", "batch_payload", "run_batch", "result_columns", "ResultStore",
    "ProgressBar", "BatchDone", "CampaignSummary", "summarize", "plot_metric_histogram",
    "plot_metric_vs_parameter", "summary_files", "CampaignResult", "run_campaign", "CampaignError",
]

#: Distributions a parameter may be drawn from, with their required arguments.
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("mean", "std")}
#: Statuses of a case: those of a closed-loop run, then the failures before or around one.
CASE_STATUSES = ("completed", "fell", "lift-off", "non-finite", "solver failure",
                 "invalid parameters", "build failed", "design failed", "error", "worker lost")
#: Result columns that depend on the machine, the worker or the batching, not on the case.
NONDETERMINISTIC_COLUMNS = ("solve_time_mean_ms", "solve_time_max_ms", "real_time_factor", "case_wall_s",
                            "batch_id", "worker")
#: Quantiles of the metric distributions in the summary.
SUMMARY_QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)

_TOP_KEYS = ("name", "description", "vehicle", "seed", "samples", "speeds", "controllers", "manoeuvres",
             "parameters", "loop", "execution", "summary")
_PARAMETER_KEYS = ("values", "distribution", "low", "high", "mean", "std", "min", "max")
_LOOP_FLOATS = ("plant_step", "extra_time", "fall_roll")
_LOOP_TABLES = ("rider_lag", "rider_delay", "sensor_noise", "initial_offsets")
_LOOP_KEYS = (*_LOOP_FLOATS, *_LOOP_TABLES, "seed", "speed_gains")
_EXECUTION_KEYS = ("batch_size", "retries")
_SUMMARY_KEYS = ("metrics", "worst_metric", "worst_count")
_NUMERIC_METRICS = tuple(m for m in METRIC_NAMES if m != "status")
_DEFAULT_SUMMARY_METRICS = ("lateral_error_rms_m", "lateral_error_max_m", "steer_torque_peak_nm", "roll_peak_deg")
_CASE_COLUMNS = ("case_id", "set_id", "sample", "controller", "manoeuvre", "speed_mps")
_STRING_COLUMNS = ("case_id", "set_id", "controller", "manoeuvre", "status", "message", "batch_id", "worker")
_INT_COLUMNS = ("sample", "fallback_steps")
_MESSAGE_LIMIT = 400


class CampaignError(PtwctlError):
    """The campaign could not go on (the cluster went away); the stored batches are kept for ``resume``."""


# --------------------------------------------------------------------------- spec

@dataclass(frozen=True)
class ParameterSpec:
    """How one parameter (by key path) varies.

    Attributes
    ----------
    key : str
        Dotted key path into the parameter set, e.g. ``"rider_upper_body.mass"``.
    values : tuple of float or None
        A grid; ``None`` for a distribution.
    distribution : str or None
        ``"uniform"`` (``low``, ``high``), ``"normal"`` (``mean``, ``std``) or
        ``"lognormal"`` (``mean``, ``std`` of the value itself, which is positive).
    low, high, mean, std : float or None
        The distribution's arguments.
    minimum, maximum : float or None
        Clipping bounds applied to the draws (TOML keys ``min`` and ``max``).
    """

    key: str
    values: tuple | None = None
    distribution: str | None = None
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    minimum: float | None = None
    maximum: float | None = None

    @property
    def is_grid(self) -> bool:
        """True for a ``values`` grid, False for a distribution."""
        return self.values is not None

    def draw(self, seed: int, count: int) -> np.ndarray:
        """``count`` draws from the parameter's own stream (seeded by ``seed`` and the key path), clipped.

        The first ``n`` draws do not depend on ``count``, so more samples extend a campaign.
        """
        rng = np.random.default_rng([int(seed) % 2 ** 63, _stable_int(self.key)])
        if self.distribution == "uniform":
            draws = rng.uniform(self.low, self.high, count)
        elif self.distribution == "normal":
            draws = rng.normal(self.mean, self.std, count)
        elif self.distribution == "lognormal":
            sigma2 = math.log1p((self.std / self.mean) ** 2)
            draws = rng.lognormal(math.log(self.mean) - sigma2 / 2, math.sqrt(sigma2), count)
        else:
            raise ParameterError(f"parameters.{self.key!r}: a grid has no distribution to draw from")
        low = -np.inf if self.minimum is None else self.minimum
        high = np.inf if self.maximum is None else self.maximum
        return np.clip(draws, low, high)

    def describe(self) -> str:
        """One line: the grid or the distribution with its arguments and bounds."""
        if self.is_grid:
            return f"{self.key}: values {list(self.values)}"
        args = ", ".join(f"{a} = {getattr(self, a):g}" for a in DISTRIBUTIONS[self.distribution])
        bounds = "".join(f", {label} = {value:g}" for label, value in (("min", self.minimum), ("max", self.maximum))
                         if value is not None)
        return f"{self.key}: {self.distribution} ({args}{bounds})"


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign spec (see the module docstring for the TOML form).

    Attributes
    ----------
    name, description : str
    vehicle : ParameterSet
        The base vehicle.
    vehicle_ref : str
        How the spec named it (built-in name or path).
    seed : int
    samples : int
        Monte Carlo draws of the distributed parameters (1 when there are none).
    speeds : tuple of float or None
        m/s; ``None`` rides each manoeuvre at its own default speed.
    controllers, manoeuvres : tuple of str
    parameters : tuple of ParameterSpec
    loop : dict
        :class:`ptwctl.validation.LoopOptions` fields (plain values).
    batch_size : int or None
        Most cases per batch (``None``: chosen from the number of cases and workers).
    retries : int
        Dask retries of a batch whose function raised.
    summary_metrics : tuple of str
        Metrics whose distributions the summary reports and plots.
    worst_metric : str
        The metric that ranks the worst cases (after every non-completed case).
    worst_count : int
    origin : str
        File the spec came from.
    text : str
        The spec as TOML (echoed into the output folder).
    """

    name: str
    description: str
    vehicle: Any
    vehicle_ref: str
    seed: int
    samples: int
    speeds: tuple | None
    controllers: tuple
    manoeuvres: tuple
    parameters: tuple
    loop: dict = field(default_factory=dict)
    batch_size: int | None = None
    retries: int = 2
    summary_metrics: tuple = _DEFAULT_SUMMARY_METRICS
    worst_metric: str = "lateral_error_max_m"
    worst_count: int = 10
    origin: str = "<dict>"
    text: str = ""

    @property
    def parameter_keys(self) -> tuple:
        """The varied key paths, in spec order."""
        return tuple(p.key for p in self.parameters)

    def case_speeds(self) -> tuple:
        """Every speed a case is ridden at (m/s), sorted."""
        if self.speeds is not None:
            return tuple(sorted(set(self.speeds)))
        return tuple(sorted({default_speed(m) for m in self.manoeuvres}))

    def design_grid(self) -> tuple:
        """The speed grid every controller is designed over: covers all the campaign's speeds, so a
        case's controller does not depend on which other cases share its batch."""
        return tuple(float(v) for v in speed_grid(self.case_speeds()))

    def case_count(self) -> int:
        """How many cases the spec generates."""
        sets = self.samples
        for p in self.parameters:
            if p.is_grid:
                sets *= len(p.values)
        speeds = len(self.speeds) if self.speeds is not None else 1
        return sets * len(self.controllers) * len(self.manoeuvres) * speeds


def _fail(origin: str, where: str, value, rule: str, fix: str):
    shown = f" = {value!r}" if value is not _MISSING else ""
    raise ParameterError(f"{origin}: {where}{shown}: {rule}; {fix}")


_MISSING = object()


def _suggest(word: str, choices: Iterable[str]) -> str:
    choices = list(choices)
    close = difflib.get_close_matches(word, choices, n=1)
    return (f"did you mean {close[0]!r}? " if close else "") + f"allowed: {', '.join(choices)}"


def _number(origin, where, value, positive=False, nonnegative=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(origin, where, value, "must be a finite number", "write a number, e.g. 1.0")
    if positive and not value > 0:
        _fail(origin, where, value, "must be > 0", "give a positive value")
    if nonnegative and not value >= 0:
        _fail(origin, where, value, "must be >= 0", "give zero or a positive value")
    return float(value)


def _integer(origin, where, value, minimum) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        _fail(origin, where, value, f"must be an integer >= {minimum}", f"write e.g. {where.split('.')[-1]} = "
                                                                         f"{max(minimum, 1)}")
    return int(value)


def _names(origin, key, value, allowed) -> tuple:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        _fail(origin, key, value, "must be a non-empty list of names", f"write e.g. {key} = [{allowed[0]!r}]")
    for name in value:
        if name not in allowed:
            _fail(origin, key, value, f"unknown name {name!r}", _suggest(name, allowed))
    if len(set(value)) != len(value):
        _fail(origin, key, value, "lists a name twice", "give each once")
    return tuple(value)


def _numeric_paths(node: Mapping, prefix: str = "") -> list[str]:
    out = []
    for key, value in node.items():
        if isinstance(value, dict):
            out += _numeric_paths(value, f"{prefix}{key}.")
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append(f"{prefix}{key}")
    return out


def _check_value(origin, base, key, where, value):
    """Raise a ParameterError naming the spec entry if the base set rejects ``value`` at ``key``."""
    try:
        base.with_values({key: float(value)}, source="campaign")
    except ParameterError as exc:
        _fail(origin, where, value, f"the parameter set rejects it ({exc})", "choose a value the schema accepts")


def _parameter(origin, base, key, entry) -> ParameterSpec:
    where = f'parameters."{key}"'
    if not isinstance(entry, dict):
        _fail(origin, where, entry, "must be a table", f'write [{where}] with values = [...] or a distribution')
    paths = _numeric_paths(base.values)
    if key not in paths:
        try:
            base.get(key)
        except ParameterError:
            _fail(origin, where, _MISSING, f"no such key in the parameter set {base.name!r}",
                  _suggest(key, paths) if difflib.get_close_matches(key, paths, n=1)
                  else "give a key path section.key, e.g. \"rider_upper_body.mass\"")
        _fail(origin, where, _MISSING, f"{key} = {base.get(key)!r} is not a single number, so it cannot be varied",
              "vary a scalar parameter")
    for name in entry:
        if name not in _PARAMETER_KEYS:
            _fail(origin, f"{where}.{name}", entry[name], "unknown key", _suggest(name, _PARAMETER_KEYS))
    if ("values" in entry) == ("distribution" in entry):
        _fail(origin, where, _MISSING, "needs exactly one of values or distribution",
              'give values = [...] or distribution = "uniform" | "normal" | "lognormal" with its arguments')
    if "values" in entry:
        values = entry["values"]
        if not isinstance(values, list) or not values:
            _fail(origin, f"{where}.values", values, "must be a non-empty list of numbers", "write values = [1.0, 2.0]")
        numbers = tuple(_number(origin, f"{where}.values[{i}]", v) for i, v in enumerate(values))
        if len(set(numbers)) != len(numbers):
            _fail(origin, f"{where}.values", values, "lists a value twice (the cases would be identical)",
                  "give each value once")
        extra = [k for k in entry if k != "values"]
        if extra:
            _fail(origin, f"{where}.{extra[0]}", entry[extra[0]], "applies to distributions only",
                  "remove it or use a distribution")
        for i, v in enumerate(numbers):
            _check_value(origin, base, key, f"{where}.values[{i}]", v)
        return ParameterSpec(key=key, values=numbers)
    distribution = entry["distribution"]
    if distribution not in DISTRIBUTIONS:
        _fail(origin, f"{where}.distribution", distribution, "unknown distribution", _suggest(str(distribution),
                                                                                               DISTRIBUTIONS))
    arguments = DISTRIBUTIONS[distribution]
    for name in ("low", "high", "mean", "std"):
        if name in entry and name not in arguments:
            _fail(origin, f"{where}.{name}", entry[name], f"is not an argument of {distribution}",
                  f"{distribution} takes {' and '.join(arguments)}")
    for name in arguments:
        if name not in entry:
            _fail(origin, f"{where}.{name}", _MISSING, f"missing: {distribution} needs {' and '.join(arguments)}",
                  f"add {name} = ... in the parameter's SI unit")
    args = {name: _number(origin, f"{where}.{name}", entry[name]) for name in arguments}
    bounds = {name: _number(origin, f"{where}.{name}", entry[name]) for name in ("min", "max") if name in entry}
    if distribution == "uniform" and not args["low"] < args["high"]:
        _fail(origin, f"{where}.high", args["high"], f"must exceed low = {args['low']}", "swap or widen the range")
    if distribution in ("normal", "lognormal"):
        _number(origin, f"{where}.std", args["std"], positive=True)
    if distribution == "lognormal":
        _number(origin, f"{where}.mean", args["mean"], positive=True)
    if "min" in bounds and "max" in bounds and not bounds["min"] < bounds["max"]:
        _fail(origin, f"{where}.max", bounds["max"], f"must exceed min = {bounds['min']}", "swap or widen the bounds")
    centre = args.get("mean", (args.get("low", 0.0) + args.get("high", 0.0)) / 2)
    if ("min" in bounds and centre < bounds["min"]) or ("max" in bounds and centre > bounds["max"]):
        _fail(origin, where, centre, "the distribution's centre lies outside its [min, max] clipping bounds, "
                                     "so most draws would be clipped", "move the bounds or the distribution")
    checks = [(f"{where}.{n}", args[n]) for n in ("mean", "low", "high") if n in args]
    checks += [(f"{where}.{n}", bounds[n]) for n in bounds]
    for label, value in checks:
        _check_value(origin, base, key, label, value)
    return ParameterSpec(key=key, distribution=distribution, low=args.get("low"), high=args.get("high"),
                         mean=args.get("mean"), std=args.get("std"), minimum=bounds.get("min"),
                         maximum=bounds.get("max"))


def _loop(origin, table) -> dict:
    if not isinstance(table, dict):
        _fail(origin, "loop", table, "must be a table", "write [loop] with LoopOptions fields")
    out = {}
    for key, value in table.items():
        where = f"loop.{key}"
        if key not in _LOOP_KEYS:
            _fail(origin, where, value, "unknown loop option", _suggest(key, _LOOP_KEYS))
        if key in _LOOP_FLOATS:
            out[key] = _number(origin, where, value, positive=key != "extra_time", nonnegative=True)
        elif key == "seed":
            out[key] = _integer(origin, where, value, 0)
        elif key == "speed_gains":
            if not isinstance(value, list) or len(value) != 2:
                _fail(origin, where, value, "must be two numbers (P in N m per m/s, I in N m per m)",
                      "write speed_gains = [150.0, 30.0]")
            out[key] = [_number(origin, f"{where}[{i}]", v, nonnegative=True) for i, v in enumerate(value)]
        else:
            if not isinstance(value, dict):
                _fail(origin, where, value, "must be a table of name = number", f"write [loop.{key}]")
            out[key] = {name: _number(origin, f"{where}.{name}", v, nonnegative=key != "initial_offsets")
                        for name, v in value.items()}
    return out


def parse_campaign_spec(data: Mapping[str, Any], base_dir: str | Path = ".", origin: str = "<dict>",
                        text: str | None = None) -> CampaignSpec:
    """Validate a campaign spec mapping (as read from TOML).

    Parameters
    ----------
    data : mapping
        The spec's top-level keys (see the module docstring).
    base_dir : path
        Folder that a relative ``vehicle`` path is resolved against.
    origin : str
        Where the mapping came from, used in messages.
    text : str, optional
        The TOML text, echoed into the output folder (rendered from ``data`` when omitted).

    Returns
    -------
    CampaignSpec

    Raises
    ------
    ParameterError
        Naming the key, the value, the rule and the fix.
    """
    from ..params import builtin_sets, load_parameters
    if not isinstance(data, Mapping):
        _fail(origin, "campaign spec", type(data).__name__, "must be a table", "write key = value lines")
    for key in data:
        if key not in _TOP_KEYS:
            _fail(origin, key, data[key], "unknown key", _suggest(key, _TOP_KEYS))
    name = data.get("name", Path(origin).stem if origin != "<dict>" else "campaign")
    description = data.get("description", "")
    for label, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            _fail(origin, label, value, "must be a string", "quote it")
    vehicle_ref = data.get("vehicle", "sport")
    if not isinstance(vehicle_ref, str) or not vehicle_ref:
        _fail(origin, "vehicle", vehicle_ref, "must be a built-in set name or a TOML path",
              f"use one of {builtin_sets()} or a file path")
    reference = vehicle_ref
    if vehicle_ref not in builtin_sets() and not Path(vehicle_ref).is_absolute():
        reference = str(Path(base_dir) / vehicle_ref)
    try:
        vehicle = load_parameters(reference)
    except ParameterError as exc:
        _fail(origin, "vehicle", vehicle_ref, f"cannot be loaded ({exc})",
              f"use one of {builtin_sets()} or the path of a valid parameter file")
    if "controllers" not in data:
        _fail(origin, "controllers", _MISSING, "missing",
              f"add controllers = [\"lqr\"] (any of {', '.join(CONTROLLER_NAMES)})")
    controllers = _names(origin, "controllers", data["controllers"], CONTROLLER_NAMES)
    if "manoeuvres" not in data:
        _fail(origin, "manoeuvres", _MISSING, "missing", f"add manoeuvres = [\"lane_change\"] (any of "
                                                         f"{', '.join(MANOEUVRES)})")
    manoeuvres = _names(origin, "manoeuvres", data["manoeuvres"], tuple(MANOEUVRES))
    speeds = data.get("speeds")
    if speeds is not None:
        if not isinstance(speeds, list) or not speeds:
            _fail(origin, "speeds", speeds, "must be a non-empty list of speeds in m/s",
                  "write speeds = [15.0, 20.0], or omit it to ride each manoeuvre at its default speed")
        speeds = tuple(_number(origin, f"speeds[{i}]", v, positive=True) for i, v in enumerate(speeds))
        if len(set(speeds)) != len(speeds):
            _fail(origin, "speeds", list(speeds), "lists a speed twice", "give each once")
    table = data.get("parameters", {})
    if not isinstance(table, dict):
        _fail(origin, "parameters", table, "must be a table of key paths",
              'write [parameters."rider_upper_body.mass"] sections')
    parameters = tuple(_parameter(origin, vehicle, key, entry) for key, entry in table.items())
    distributed_parameters = [p.key for p in parameters if not p.is_grid]
    if distributed_parameters:
        if "samples" not in data:
            _fail(origin, "samples", _MISSING, f"missing: {distributed_parameters[0]} has a distribution",
                  "add samples = N (Monte Carlo draws)")
        if "seed" not in data:
            _fail(origin, "seed", _MISSING, "missing: the draws need a seed to be reproducible", "add seed = 1")
    samples = _integer(origin, "samples", data.get("samples", 1), 1)
    if samples > 1 and not distributed_parameters:
        _fail(origin, "samples", samples, "no parameter has a distribution, so every sample would be the same case",
              "give a parameter a distribution or set samples = 1")
    seed = _integer(origin, "seed", data.get("seed", 0), 0)
    loop = _loop(origin, data.get("loop", {}))
    execution = data.get("execution", {})
    if not isinstance(execution, dict):
        _fail(origin, "execution", execution, "must be a table", "write [execution] with batch_size, retries")
    for key in execution:
        if key not in _EXECUTION_KEYS:
            _fail(origin, f"execution.{key}", execution[key], "unknown key", _suggest(key, _EXECUTION_KEYS))
    batch_size = _integer(origin, "execution.batch_size", execution["batch_size"], 1) \
        if "batch_size" in execution else None
    retries = _integer(origin, "execution.retries", execution.get("retries", 2), 0)
    summary = data.get("summary", {})
    if not isinstance(summary, dict):
        _fail(origin, "summary", summary, "must be a table", "write [summary] with metrics, worst_metric, worst_count")
    for key in summary:
        if key not in _SUMMARY_KEYS:
            _fail(origin, f"summary.{key}", summary[key], "unknown key", _suggest(key, _SUMMARY_KEYS))
    metrics = _names(origin, "summary.metrics", summary["metrics"], _NUMERIC_METRICS) \
        if "metrics" in summary else _DEFAULT_SUMMARY_METRICS
    worst_metric = summary.get("worst_metric", "lateral_error_max_m")
    if worst_metric not in _NUMERIC_METRICS:
        _fail(origin, "summary.worst_metric", worst_metric, "not a metric", _suggest(str(worst_metric),
                                                                                    _NUMERIC_METRICS))
    worst_count = _integer(origin, "summary.worst_count", summary.get("worst_count", 10), 1)
    if text is None:
        import tomli_w
        text = tomli_w.dumps(dict(data))
    return CampaignSpec(name=name, description=description, vehicle=vehicle, vehicle_ref=vehicle_ref, seed=seed,
                        samples=samples, speeds=speeds, controllers=controllers, manoeuvres=manoeuvres,
                        parameters=parameters, loop=loop, batch_size=batch_size, retries=retries,
                        summary_metrics=tuple(metrics), worst_metric=worst_metric, worst_count=worst_count,
                        origin=origin, text=text)


def load_campaign_spec(path: str | Path) -> CampaignSpec:
    """Load and validate a campaign spec TOML file (a relative ``vehicle`` path is relative to the file)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{path}: cannot read the campaign spec ({exc}); give the path of a TOML file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML ({exc}); fix the syntax") from None
    return parse_campaign_spec(data, base_dir=path.parent, origin=str(path), text=text)


# --------------------------------------------------------------------------- cases and batches

def _stable_int(text: str) -> int:
    return int(hashlib.sha256(text.encode()).hexdigest()[:15], 16)


def _hash(content, length: int) -> str:
    text = json.dumps(content, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:length]


@dataclass(frozen=True)
class Case:
    """One closed-loop run of the campaign.

    Attributes
    ----------
    case_id : str
        Hash of everything that determines the result.
    set_id : str
        Hash of the parameter set (base vehicle and overrides): cases with equal ``set_id`` share a model.
    sample : int
        Monte Carlo draw index (0 without distributions).
    values : tuple of (str, float)
        The overrides, by key path, in spec order.
    controller, manoeuvre : str
    speed : float
        m/s.
    """

    case_id: str
    set_id: str
    sample: int
    values: tuple
    controller: str
    manoeuvre: str
    speed: float

    @property
    def overrides(self) -> dict:
        """``key path -> value``, for :meth:`ptwctl.params.ParameterSet.with_values`."""
        return dict(self.values)

    def fields(self) -> dict:
        """The case's columns of a result row."""
        row = {"case_id": self.case_id, "set_id": self.set_id, "sample": self.sample,
               "controller": self.controller, "manoeuvre": self.manoeuvre, "speed_mps": self.speed}
        row.update({f"param.{key}": value for key, value in self.values})
        return row


@dataclass(frozen=True)
class Batch:
    """Cases of one parameter set run by one task.

    Attributes
    ----------
    batch_id : str
        Hash of the case ids: a retried batch writes the same part file.
    set_id : str
    cases : tuple of Case
    """

    batch_id: str
    set_id: str
    cases: tuple


def _parameter_sets(spec: CampaignSpec) -> list[tuple[int, tuple]]:
    """``(sample, ((key, value), ...))`` per parameter set: grids (full factorial) times samples."""
    import itertools
    draws = {p.key: p.draw(spec.seed, spec.samples) for p in spec.parameters if not p.is_grid}
    grids = [p for p in spec.parameters if p.is_grid]
    out = []
    for combination in itertools.product(*[p.values for p in grids]):
        grid_values = dict(zip((p.key for p in grids), combination))
        for sample in range(spec.samples):
            values = tuple((p.key, float(grid_values[p.key]) if p.is_grid else float(draws[p.key][sample]))
                           for p in spec.parameters)
            out.append((sample, values))
    return out


def generate_cases(spec: CampaignSpec) -> list[Case]:
    """Every case of the campaign, in a deterministic order (parameter set, controller, manoeuvre, speed).

    The draws depend only on the seed, the key path and the sample index; the case id on the content.
    """
    vehicle = spec.vehicle.digest()
    grid = list(spec.design_grid())
    cases = []
    for sample, values in _parameter_sets(spec):
        set_id = _hash({"vehicle": vehicle, "values": dict(values)}, 12)
        for controller in spec.controllers:
            for name in spec.manoeuvres:
                for speed in (spec.speeds if spec.speeds is not None else (default_speed(name),)):
                    content = {"vehicle": vehicle, "values": dict(values), "sample": sample, "controller": controller,
                               "manoeuvre": name, "speed": float(speed), "loop": spec.loop, "design_grid": grid}
                    cases.append(Case(case_id=_hash(content, 16), set_id=set_id, sample=sample, values=values,
                                      controller=controller, manoeuvre=name, speed=float(speed)))
    return cases


def plan_batches(cases: Iterable[Case], batch_size: int | None = None, workers: int = 1) -> list[Batch]:
    """Group cases by parameter set, then split groups larger than ``batch_size``.

    Parameters
    ----------
    cases : iterable of Case
    batch_size : int, optional
        Most cases per batch; default ``min(64, ceil(cases / (3 workers)))``, so that there are at least
        about three batches per worker to balance the load.
    workers : int
        Number of workers (for the default batch size).
    """
    cases = list(cases)
    if batch_size is None:
        batch_size = min(64, max(1, math.ceil(len(cases) / (3 * max(1, workers)))))
    groups: dict[str, list[Case]] = {}
    for case in cases:
        groups.setdefault(case.set_id, []).append(case)
    batches = []
    for set_id, group in groups.items():
        group.sort(key=lambda c: (c.controller, c.manoeuvre, c.speed, c.sample))
        chunks = math.ceil(len(group) / batch_size)
        size = math.ceil(len(group) / chunks)
        for start in range(0, len(group), size):
            chunk = tuple(group[start:start + size])
            batches.append(Batch(_hash(sorted(c.case_id for c in chunk), 16), set_id, chunk))
    return batches


def batch_payload(spec: CampaignSpec, batch: Batch) -> dict:
    """The plain, picklable task input of a batch: the base vehicle as a raw dict, never a model."""
    return {"batch_id": batch.batch_id, "vehicle": {"raw": spec.vehicle.to_raw(), "digest": spec.vehicle.digest(),
                                                    "origin": spec.vehicle.origin},
            "overrides": batch.cases[0].overrides, "design_grid": list(spec.design_grid()), "loop": dict(spec.loop),
            "cases": [case.fields() for case in batch.cases]}


# --------------------------------------------------------------------------- worker side

class _LRU(OrderedDict):
    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def get_or_make(self, key, make: Callable):
        if key in self:
            self.move_to_end(key)
            return self[key]
        value = make()
        self[key] = value
        while len(self) > self.size:
            self.popitem(last=False)
        return value


_LOCAL = threading.local()


def _caches() -> dict:
    """Per-thread caches of the worker (a controller is stateful, so threads never share one)."""
    if not hasattr(_LOCAL, "caches"):
        _LOCAL.caches = {"base": _LRU(2), "params": _LRU(8), "model": _LRU(4), "family": _LRU(4),
                         "controller": _LRU(16)}
    return _LOCAL.caches


def _message(exc: BaseException) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= _MESSAGE_LIMIT else text[:_MESSAGE_LIMIT - 3] + "..."


def _outcome(value):
    """Cache failures too, so a failing design is not repeated for every case of a batch."""
    if isinstance(value, BaseException):
        raise value
    return value


def _cached(cache: _LRU, key, make: Callable):
    def attempt():
        try:
            return make()
        except Exception as exc:  # noqa: BLE001 - recorded as the case's status
            return exc
    return _outcome(cache.get_or_make(key, attempt))


def _worker_parameters(payload: Mapping):
    from ..params import parse_parameters
    caches = _caches()
    vehicle = payload["vehicle"]
    base = caches["base"].get_or_make(vehicle["digest"], lambda: parse_parameters(vehicle["raw"],
                                                                                  origin=vehicle["origin"]))
    overrides = payload["overrides"]
    if not overrides:
        return base
    key = (vehicle["digest"], _hash(overrides, 16))
    return _cached(caches["params"], key, lambda: base.with_values(overrides, source="campaign"))


def _worker_controller(model, digest: str, name: str, grid: tuple):
    from ..plant.schedule import plant_family
    from .controllers import make_controller
    caches = _caches()
    family = _cached(caches["family"], (digest, grid), lambda: plant_family(model, np.array(grid)))
    return _cached(caches["controller"], (digest, name, grid), lambda: make_controller(name, model, family=family))


def _worker_id() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def _failure_row(case: Mapping, status: str, message: str, batch_id: str, worker: str = "") -> dict:
    row = dict(case)
    row.update({"status": status, "message": message, "batch_id": batch_id, "worker": worker})
    return row


def run_batch(payload: Mapping) -> list[dict]:
    """Run the cases of one batch (the Dask task); one result row per case, never raising for a case.

    Builds the parameter set from the raw dict, the model (compiled, disk-cached by digest) and each
    controller (designed over the campaign's speed grid) once per worker thread.

    Parameters
    ----------
    payload : dict
        From :func:`batch_payload`.

    Returns
    -------
    list of dict
        The case columns, ``status``, ``message``, the metrics, ``case_wall_s``, ``batch_id``, ``worker``.
    """
    from ..plant import build_model
    from .closed_loop import LoopOptions, run_closed_loop
    from .manoeuvres import manoeuvre
    from .metrics import run_metrics
    batch_id, cases, worker = payload["batch_id"], payload["cases"], _worker_id()
    try:
        params = _worker_parameters(payload)
    except Exception as exc:  # noqa: BLE001 - recorded, the campaign goes on
        status = "invalid parameters" if isinstance(exc, ParameterError) else "error"
        return [_failure_row(case, status, _message(exc), batch_id, worker) for case in cases]
    digest = params.digest()
    try:
        model = _cached(_caches()["model"], digest, lambda: build_model(params))
    except Exception as exc:  # noqa: BLE001
        return [_failure_row(case, "build failed", _message(exc), batch_id, worker) for case in cases]
    loop = dict(payload["loop"])
    if "speed_gains" in loop:
        loop["speed_gains"] = tuple(loop["speed_gains"])
    options = LoopOptions(**loop)
    grid = tuple(payload["design_grid"])
    rows = []
    for case in cases:
        start = time.perf_counter()
        try:
            controller = _worker_controller(model, digest, case["controller"], grid)
        except Exception as exc:  # noqa: BLE001
            rows.append(_failure_row(case, "design failed", _message(exc), batch_id, worker))
            continue
        try:
            run = run_closed_loop(model, controller, manoeuvre(case["manoeuvre"], case["speed_mps"]), options,
                                  name=case["controller"])
            metrics = run_metrics(run)
        except Exception as exc:  # noqa: BLE001
            rows.append(_failure_row(case, "error", _message(exc), batch_id, worker))
            continue
        row = dict(case)
        row.update(metrics)
        row.update({"message": " ".join(run.message.split()), "case_wall_s": time.perf_counter() - start,
                    "batch_id": batch_id, "worker": worker})
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- store

def result_columns(spec: CampaignSpec) -> list[str]:
    """Columns of a result row, in file order."""
    return [*_CASE_COLUMNS, *(f"param.{k}" for k in spec.parameter_keys), "status", "message", *_NUMERIC_METRICS,
            "case_wall_s", "batch_id", "worker"]


def _atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``path`` via a temporary sibling and a rename: a reader sees the old file or the new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp"
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        with open(tmp, mode, **({} if isinstance(data, bytes) else {"newline": "", "encoding": "utf-8"})) as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _parse(column: str, text: str):
    if column in _STRING_COLUMNS:
        return text
    if column in _INT_COLUMNS:
        return int(text) if text else None
    return float(text) if text else float("nan")


class ResultStore:
    """The campaign's result rows: one CSV part file per batch under ``FOLDER/results``.

    Each part is written whole and renamed into place, so an interruption
    leaves complete parts only; the store is their union.  A part's name is
    its batch id (a hash of its case ids), so a retried batch replaces its own
    part with identical rows.  Reading keeps the first row of a case id and
    counts any further ones in :attr:`duplicates`.
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.parts = self.folder / "results"
        self.duplicates: list[str] = []

    def part_files(self) -> list[Path]:
        """The complete part files, sorted by name."""
        return sorted(self.parts.glob("part-*.csv")) if self.parts.is_dir() else []

    def write_batch(self, batch_id: str, rows: list[dict], columns: list[str]) -> Path:
        """Write one batch's rows atomically as ``results/part-<batch_id>.csv``."""
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
        path = self.parts / f"part-{batch_id}.csv"
        _atomic_write(path, buffer.getvalue())
        return path

    def read(self, typed: bool = True) -> list[dict]:
        """Every stored row, one per case id (the first found), in part-file order.

        Parameters
        ----------
        typed : bool
            Convert numbers (``nan`` for blanks); False keeps the CSV text exactly.
        """
        seen: set[str] = set()
        self.duplicates = []
        rows = []
        for path in self.part_files():
            with open(path, newline="", encoding="utf-8") as handle:
                for row in csv.DictReader(handle):
                    if row["case_id"] in seen:
                        self.duplicates.append(row["case_id"])
                        continue
                    seen.add(row["case_id"])
                    rows.append({k: _parse(k, v) for k, v in row.items()} if typed else row)
        return rows

    def finished_ids(self) -> set[str]:
        """Ids of the stored cases."""
        return {row["case_id"] for row in self.read(typed=False)}


# --------------------------------------------------------------------------- progress

class ProgressBar:
    """A text progress bar on a stream (stderr): ``\\r`` updates on a terminal, a line per tenth otherwise."""

    def __init__(self, total: int, done: int = 0, stream=sys.stderr, label: str = "campaign", width: int = 28):
        self.total, self.done, self.failed = total, done, 0
        self.stream, self.label, self.width = stream, label, width
        self.start = time.perf_counter()
        self.initial = done
        self._tty = bool(getattr(stream, "isatty", lambda: False)())
        self._last_tenth = -1
        self._last_draw = 0.0
        self.update(0)

    def line(self) -> str:
        """The bar as text."""
        fraction = self.done / self.total if self.total else 1.0
        filled = int(round(self.width * fraction))
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.initial) / elapsed if elapsed > 0 else 0.0
        remaining = (self.total - self.done) / rate if rate > 0 else float("nan")
        eta = f"eta {remaining:.0f} s" if math.isfinite(remaining) else "eta --"
        return (f"{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} cases "
                f"({100 * fraction:.0f} %)  {rate:.2f} cases/s  {eta}  not completed {self.failed}")

    def update(self, cases: int, failed: int = 0) -> None:
        """Count ``cases`` more finished cases, ``failed`` of them not completed."""
        self.done += cases
        self.failed += failed
        if self.stream is None:
            return
        now = time.perf_counter()
        if self._tty:
            if now - self._last_draw > 0.1 or self.done >= self.total:
                self.stream.write("\r" + self.line())
                self.stream.flush()
                self._last_draw = now
            return
        tenth = int(10 * self.done / self.total) if self.total else 10
        if tenth != self._last_tenth:
            self._last_tenth = tenth
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the bar's line."""
        if self.stream is not None and self._tty:
            self.stream.write("\r" + self.line() + "\n")
            self.stream.flush()


# --------------------------------------------------------------------------- summary

def _finite(values) -> np.ndarray:
    array = np.asarray([v for v in values if isinstance(v, (int, float)) and v is not None], float)
    return array[np.isfinite(array)]


@dataclass
class CampaignSummary:
    """Success rates, metric distributions per controller and the worst cases.

    Attributes
    ----------
    cases : int
    status_counts : dict
        ``controller -> status -> count``.
    success_rate : dict
        ``controller -> completed fraction``.
    distributions : dict
        ``controller -> metric -> {"count", "mean", "min", "q05", ..., "q95", "max"}`` over completed runs.
    worst : list of dict
        The worst rows: every non-completed case first, then by ``worst_metric`` (largest first).
    worst_metric : str
    parameter_keys : tuple of str
    """

    cases: int
    status_counts: dict
    success_rate: dict
    distributions: dict
    worst: list
    worst_metric: str
    parameter_keys: tuple

    def to_json(self) -> dict:
        """A JSON-ready dict (NaN as null)."""
        def clean(value):
            if isinstance(value, float) and not math.isfinite(value):
                return None
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            if isinstance(value, list):
                return [clean(v) for v in value]
            return value
        return clean(dataclasses.asdict(self))

    def text(self) -> str:
        """The summary as Markdown."""
        lines = [f"{self.cases} cases", "", "## Success rate per controller", "",
                 "| controller | cases | completed | success | other statuses |", "|---|---|---|---|---|"]
        for controller, counts in self.status_counts.items():
            total = sum(counts.values())
            others = ", ".join(f"{s} {n}" for s, n in counts.items() if s != "completed") or "-"
            lines.append(f"| {controller} | {total} | {counts.get('completed', 0)} | "
                         f"{100 * self.success_rate[controller]:.1f} % | {others} |")
        lines += ["", "## Metric distributions over completed runs", ""]
        names = ["q05", "q25", "q50", "q75", "q95"]
        lines += ["| controller | metric | n | mean | min | " + " | ".join(names) + " | max |",
                  "|---|---|---|---|---|" + "---|" * len(names) + "---|"]
        for controller, metrics in self.distributions.items():
            for metric, stats in metrics.items():
                cells = [f"{stats[k]:.4g}" for k in ("mean", "min", *names, "max")]
                lines.append(f"| {controller} | {metric} | {stats['count']} | " + " | ".join(cells) + " |")
        lines += ["", f"## Worst cases (not completed first, then largest {self.worst_metric})", ""]
        params = [f"param.{k}" for k in self.parameter_keys]
        lines += ["| case | controller | manoeuvre | speed | " + " | ".join(k[6:] for k in params)
                  + f" | status | {self.worst_metric} | message |",
                  "|---|---|---|---|" + "---|" * len(params) + "---|---|---|"]
        for row in self.worst:
            cells = [row["case_id"], row["controller"], row["manoeuvre"], f"{row['speed_mps']:g}"]
            cells += [f"{row.get(k, float('nan')):.5g}" for k in params]
            cells += [row["status"], f"{row.get(self.worst_metric, float('nan')):.4g}", row.get("message", "")]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def summarize(rows: list[dict], metrics: Iterable[str] = _DEFAULT_SUMMARY_METRICS,
              worst_metric: str = "lateral_error_max_m", worst_count: int = 10,
              parameter_keys: Iterable[str] = ()) -> CampaignSummary:
    """Summarise typed result rows (from :meth:`ResultStore.read`).

    Parameters
    ----------
    rows : list of dict
    metrics : iterable of str
        Metrics whose distributions are reported (over completed runs).
    worst_metric : str
        Ranks the worst cases after every non-completed one.
    worst_count : int
    parameter_keys : iterable of str
        The varied key paths (shown with the worst cases).
    """
    controllers = sorted({r["controller"] for r in rows}, key=lambda c: (c not in CONTROLLER_NAMES,
                                                                          CONTROLLER_NAMES.index(c)
                                                                          if c in CONTROLLER_NAMES else 0, c))
    counts, rates, distributions = {}, {}, {}
    for controller in controllers:
        mine = [r for r in rows if r["controller"] == controller]
        status_counts: dict[str, int] = {}
        for row in mine:
            status_counts[row["status"]] = status_counts.get(row["status"], 0) + 1
        counts[controller] = dict(sorted(status_counts.items(), key=lambda kv: (
            CASE_STATUSES.index(kv[0]) if kv[0] in CASE_STATUSES else len(CASE_STATUSES), kv[0])))
        rates[controller] = status_counts.get("completed", 0) / len(mine)
        completed = [r for r in mine if r["status"] == "completed"]
        distributions[controller] = {}
        for metric in metrics:
            values = _finite(r.get(metric) for r in completed)
            stats = {"count": int(values.size)}
            if values.size:
                stats.update(mean=float(values.mean()), min=float(values.min()), max=float(values.max()))
                stats.update({f"q{int(round(100 * q)):02d}": float(np.quantile(values, q)) for q in SUMMARY_QUANTILES})
            else:
                stats.update({k: float("nan") for k in ("mean", "min", "max")})
                stats.update({f"q{int(round(100 * q)):02d}": float("nan") for q in SUMMARY_QUANTILES})
            distributions[controller][metric] = stats

    def badness(row):
        value = row.get(worst_metric, float("nan"))
        value = value if isinstance(value, float) and math.isfinite(value) else -math.inf
        return (row["status"] == "completed", -value, row["case_id"])
    worst = [dict(r) for r in sorted(rows, key=badness)[:worst_count]]
    return CampaignSummary(cases=len(rows), status_counts=counts, success_rate=rates, distributions=distributions,
                           worst=worst, worst_metric=worst_metric, parameter_keys=tuple(parameter_keys))


def plot_metric_histogram(rows: list[dict], metric: str, ax=None, bins: int = 20):
    """Histogram of ``metric`` over completed runs, one per controller, on ``ax``; returns ``ax``."""
    import matplotlib.pyplot as plt
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    controllers = sorted({r["controller"] for r in rows})
    data = {c: _finite(r.get(metric) for r in rows if r["controller"] == c and r["status"] == "completed")
            for c in controllers}
    every = np.concatenate([v for v in data.values()] or [np.zeros(0)])
    edges = np.histogram_bin_edges(every, bins=bins) if every.size else bins
    for controller, values in data.items():
        if values.size:
            ax.hist(values, bins=edges, alpha=0.55, label=f"{controller} (n = {values.size})")
    ax.set_xlabel(metric)
    ax.set_ylabel("cases")
    ax.set_title(f"{metric}, completed runs")
    if every.size:
        ax.legend()
    return ax


def plot_metric_vs_parameter(rows: list[dict], metric: str, column: str, ax=None):
    """``metric`` against a row column (``param.<key>`` or ``speed_mps``), per controller, on ``ax``.

    Completed runs are dots; the other cases are crosses on the top edge.  Returns ``ax``.
    """
    import matplotlib.pyplot as plt
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    finite = _finite(r.get(metric) for r in rows if r["status"] == "completed")
    top = float(finite.max()) * 1.05 if finite.size else 1.0
    for index, controller in enumerate(sorted({r["controller"] for r in rows})):
        color = f"C{index}"
        mine = [r for r in rows if r["controller"] == controller]
        ok = [(r[column], r.get(metric)) for r in mine if r["status"] == "completed"]
        bad = [r[column] for r in mine if r["status"] != "completed"]
        if ok:
            ax.plot(*zip(*ok), "o", ms=4, alpha=0.7, color=color, label=controller)
        if bad:
            ax.plot(bad, [top] * len(bad), "x", color=color, label=f"{controller}: not completed ({len(bad)})")
    ax.set_xlabel(column.removeprefix("param."))
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {column.removeprefix('param.')}")
    if rows:
        ax.legend(fontsize=8)
    return ax


def _figure_bytes(draw: Callable) -> bytes:
    from matplotlib.figure import Figure  # no pyplot: the user's backend and figures are left alone
    figure = Figure(figsize=(6.4, 4.2))
    ax = figure.subplots()
    draw(ax)
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    return buffer.getvalue()


def summary_files(spec: CampaignSpec, rows: list[dict], summary: CampaignSummary, raw_rows: list[dict],
                  plots: bool = True) -> dict:
    """The files of the ``summary/`` folder: ``results.csv`` (sorted by case id), ``summary.md``,
    ``summary.json``, ``worst_cases.csv`` and ``figures/*.png``."""
    columns = result_columns(spec)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in sorted(raw_rows, key=lambda r: r["case_id"]):
        writer.writerow(row)
    worst = io.StringIO()
    writer = csv.DictWriter(worst, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    by_id = {r["case_id"]: r for r in raw_rows}
    for row in summary.worst:
        writer.writerow(by_id[row["case_id"]])
    header = [f"# Campaign {spec.name}", ""] + ([spec.description, ""] if spec.description else []) + [
              f"vehicle {spec.vehicle_ref}, seed {spec.seed}, samples {spec.samples}, controllers "
              f"{', '.join(spec.controllers)}, manoeuvres {', '.join(spec.manoeuvres)}, speeds "
              f"{'default' if spec.speeds is None else ', '.join(f'{v:g}' for v in spec.speeds)} m/s", ""]
    header += [f"- {p.describe()}" for p in spec.parameters] + ["", ""]
    files = {"results.csv": buffer.getvalue(), "worst_cases.csv": worst.getvalue(),
             "summary.json": json.dumps(summary.to_json(), indent=1) + "\n"}
    figures = []
    if plots and rows:
        for metric in spec.summary_metrics:
            name = f"figures/hist_{metric}.png"
            files[name] = _figure_bytes(lambda ax, m=metric: plot_metric_histogram(rows, m, ax=ax))
            figures.append(name)
        columns_x = [f"param.{k}" for k in spec.parameter_keys]
        if len(spec.case_speeds()) > 1:
            columns_x.append("speed_mps")
        for column in columns_x:
            name = f"figures/{spec.worst_metric}_vs_{column.removeprefix('param.')}.png"
            files[name] = _figure_bytes(lambda ax, c=column: plot_metric_vs_parameter(rows, spec.worst_metric, c,
                                                                                       ax=ax))
            figures.append(name)
    text = "\n".join(header) + summary.text()
    if figures:
        text += "\n## Figures\n\n" + "".join(f"![{f}]({f})\n" for f in figures)
    files["summary.md"] = text
    return files


# --------------------------------------------------------------------------- driver

@dataclass(frozen=True)
class BatchDone:
    """What the ``on_batch`` callback of :func:`run_campaign` receives after each stored batch.

    Attributes
    ----------
    batch_id : str
    rows : list of dict
    done, total : int
        Cases stored so far (including resumed ones) and in the campaign.
    client : distributed.Client
    """

    batch_id: str
    rows: list
    done: int
    total: int
    client: Any


@dataclass
class CampaignResult:
    """The outcome of :func:`run_campaign`.

    Attributes
    ----------
    out : pathlib.Path
    spec : CampaignSpec
    total : int
        Cases in the campaign.
    ran, skipped : int
        Cases run now, and found in the store (resume).
    rows : list of dict
        Typed rows of the campaign's cases, sorted by case id.
    summary : CampaignSummary
    elapsed_s : float
        Wall time of the execution (cluster start excluded).
    workers : int
    """

    out: Path
    spec: CampaignSpec
    total: int
    ran: int
    skipped: int
    rows: list
    summary: CampaignSummary
    elapsed_s: float
    workers: int

    @property
    def throughput(self) -> float:
        """Cases run per second of execution."""
        return self.ran / self.elapsed_s if self.elapsed_s > 0 else float("nan")


@contextlib.contextmanager
def _dask_client(client, scheduler: str | None, workers: int | None):
    if client is not None:
        yield client
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("campaigns run on dask.distributed, which is not installed; "
                             "pip install 'ptwctl[dist]'") from None
    if scheduler:
        try:
            own = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise ParameterError(f"--scheduler {scheduler!r}: cannot connect ({exc}); give the address of a "
                                 f"running dask scheduler, e.g. tcp://host:8786") from None
        try:
            yield own
        finally:
            own.close()
        return
    import logging
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    own = Client(cluster)
    try:
        yield own
    finally:
        own.close()
        cluster.close()


def _lost_rows(batch: Batch, exc: BaseException) -> list[dict]:
    message = _message(exc) + " (the case killed its worker process on every attempt)"
    return [_failure_row(case.fields(), "worker lost", message, batch.batch_id) for case in batch.cases]


def _execute(client, spec: CampaignSpec, batches: list[Batch], store: ResultStore, bar: ProgressBar,
             on_batch: Callable | None, total: int, written: set) -> None:
    from distributed import as_completed
    try:
        from distributed import KilledWorker
    except ImportError:  # older distributed
        from distributed.scheduler import KilledWorker
    import uuid
    columns = result_columns(spec)
    pending: dict[str, Batch] = {}
    live: dict[str, Any] = {}
    token = uuid.uuid4().hex[:8]  # task keys of this run only; idempotency rests on the part names

    def submit(batch: Batch):
        key = f"ptwctl-campaign-{batch.batch_id}-{token}"
        pending[key] = batch
        live[key] = client.submit(run_batch, batch_payload(spec, batch), key=key, retries=spec.retries, pure=False)
        return live[key]

    futures = as_completed([submit(b) for b in batches])
    try:
        for future in futures:
            batch = pending.pop(future.key)
            live.pop(future.key, None)
            if future.status == "finished":
                rows = future.result()
            elif future.status == "error":
                exc = future.exception()
                if isinstance(exc, KilledWorker) and len(batch.cases) > 1:
                    for case in batch.cases:  # find the case at fault: only it is recorded as lost
                        futures.add(submit(Batch(_hash([case.case_id], 16), batch.set_id, (case,))))
                    future.release()
                    continue
                rows = _lost_rows(batch, exc) if isinstance(exc, KilledWorker) else [
                    _failure_row(c.fields(), "error", _message(exc), batch.batch_id) for c in batch.cases]
            else:
                raise CampaignError(f"batch {batch.batch_id} was {future.status} (the scheduler or client went "
                                    f"away); rerun with --resume to finish the campaign")
            future.release()
            expected = {c.case_id: c for c in batch.cases}
            rows = [r for r in rows if r.get("case_id") in expected]
            missing = set(expected) - {r["case_id"] for r in rows}
            rows += [_failure_row(expected[i].fields(), "error", "the batch returned no row for this case",
                                  batch.batch_id) for i in sorted(missing)]
            rows = [r for r in rows if r["case_id"] not in written]  # never a second row for a case
            if rows:
                store.write_batch(batch.batch_id, rows, columns)
                written.update(r["case_id"] for r in rows)
            bar.update(len(rows), sum(r.get("status") != "completed" for r in rows))
            if on_batch is not None:
                on_batch(BatchDone(batch.batch_id, rows, bar.done, total, client))
    finally:
        if live:  # interrupted: nothing more is stored; the stored batches stay for resume
            with contextlib.suppress(Exception):
                client.cancel(list(live.values()))


def run_campaign(spec: CampaignSpec | str | Path, out: str | Path, *, client=None, scheduler: str | None = None,
                 workers: int | None = None, resume: bool = False, batch_size: int | None = None,
                 progress=sys.stderr, plots: bool = True,
                 on_batch: Callable[[BatchDone], None] | None = None) -> CampaignResult:
    """Run a campaign on Dask and write its store, summary and figures into ``out``.

    Parameters
    ----------
    spec : CampaignSpec or path
    out : path
        Output folder: ``campaign.toml`` (the spec), ``results/part-*.csv`` (the store) and
        ``summary/`` (``results.csv``, ``summary.md``, ``summary.json``, ``worst_cases.csv``, ``figures/``).
    client : distributed.Client, optional
        Use this client (not closed afterwards).
    scheduler : str, optional
        Address of a running scheduler; default: a LocalCluster with one single-threaded worker
        process per core (``workers`` of them when given).
    workers : int, optional
    resume : bool
        Skip the cases already in ``out``'s store; without it, an ``out`` holding results is an error.
    batch_size : int, optional
        Overrides the spec's ``execution.batch_size``.
    progress : file or None
        Stream of the progress bar (stderr by default).
    plots : bool
        Write the figures.
    on_batch : callable, optional
        Called with a :class:`BatchDone` after each batch is stored (an exception it raises interrupts
        the campaign, leaving the stored batches for ``resume``).

    Returns
    -------
    CampaignResult
    """
    if not isinstance(spec, CampaignSpec):
        spec = load_campaign_spec(spec)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ParameterError(f"--workers {workers!r}: must be a positive integer; give e.g. --workers 2")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise ParameterError(f"batch_size {batch_size!r}: must be a positive integer; give e.g. 8")
    out = Path(out)
    store = ResultStore(out)
    if store.part_files() and not resume:
        raise ResultExistsError(f"{out}: holds results of a campaign; pass --resume to continue it, "
                                f"or choose another --out")
    cases = generate_cases(spec)
    ids = {c.case_id for c in cases}
    done = store.finished_ids() & ids
    todo = [c for c in cases if c.case_id not in done]
    out.mkdir(parents=True, exist_ok=True)
    _atomic_write(out / "campaign.toml", spec.text)
    bar = ProgressBar(len(cases), len(done), stream=progress)
    elapsed, n_workers = 0.0, 0
    try:
        if todo:
            with _dask_client(client, scheduler, workers) as dask_client:
                n_workers = len(dask_client.scheduler_info().get("workers", {})) or workers or 1
                batches = plan_batches(todo, batch_size or spec.batch_size, n_workers)
                start = bar.start = time.perf_counter()
                _execute(dask_client, spec, batches, store, bar, on_batch, len(cases), set(done))
                elapsed = time.perf_counter() - start
    finally:
        bar.close()
    raw = [r for r in store.read(typed=False) if r["case_id"] in ids]
    raw.sort(key=lambda r: r["case_id"])
    rows = [{k: _parse(k, v) for k, v in r.items()} for r in raw]
    summary = summarize(rows, spec.summary_metrics, spec.worst_metric, spec.worst_count, spec.parameter_keys)
    write_result_folder(out / "summary", summary_files(spec, rows, summary, raw, plots), force=True)
    return CampaignResult(out=out, spec=spec, total=len(cases), ran=len(todo), skipped=len(done), rows=rows,
                          summary=summary, elapsed_s=elapsed, workers=n_workers)
