"""Sweep files (TOML): a base scenario and the runs of a parameter study.

A sweep file names a base scenario (a file of ``scenarios/``, relative to the sweep file,
or the scenario's tables inline under ``[base]``: ``[base.scenario]`` with duration and
step, ``[base.parameters]``, ``[base.initial]``, ``[base.drive.*]``), the swept quantities
and the design: a full grid over their listed values, or N Latin
hypercube samples (seeded) from stated distributions. Each swept quantity writes one or
more FMU parameters: the value itself, or the value times a factor (the cargo's moment of
inertia follows its mass, ``cargo.J = m (3 m)^2 / 12``; both ropes take one length)::

    [sweep]
    title = "Industrial crane: payload x rope length"
    scenario = "../scenarios/industrial.toml"
    variant = "payload_2e4"  # optional: a run of the scenario as the base (default: its
                             # [parameters] and [initial], the varied parameters at the FMU's start)
    duration = 10.0          # optional: s, instead of the scenario's (whole number of its steps)
    design = "grid"          # or "samples"
    # samples = 1000; seed = 1                        (design = "samples")
    # metrics = ["swing1_max", ...]                   (default: all, see sweep_metrics.py)

    [[quantity]]
    name = "payload"         # column of the results table
    unit = "kg"
    parameters = { "cargo.m" = 1.0, "cargo.J" = 5.333333 }   # or a list: each gets the value
    values = [1.0e4, 2.0e4, 3.0e4]                  # grid
    # uniform = [1.0e4, 3.0e4] | loguniform = [lo, hi] | normal = [mean, sd]   (samples)

Every error is a :class:`~crane_scenarios.common.scenario.ScenarioError` naming the file and key.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from crane.parameters import BY_FMI_NAME

from . import metrics as sweep_metrics
from ..common.scenario import Scenario, ScenarioError, load, parse, read_toml

DESIGNS = ("grid", "samples")
DISTRIBUTIONS = {
    "uniform": "[low, high]: uniform between the two",
    "loguniform": "[low, high] (both > 0): uniform in the logarithm",
    "normal": "[mean, standard deviation]",
}
MAX_RUNS = 1_000_000


@dataclass(frozen=True)
class Quantity:
    """One swept quantity: its values (grid) or distribution (samples), and the FMU
    parameters it writes, each as factor x value."""

    name: str
    unit: str
    parameters: tuple[tuple[str, float], ...]   # (FMU name, factor)
    values: tuple[float, ...] = ()
    distribution: tuple[str, float, float] | None = None

    def start_values(self, value: float) -> dict:
        out = {}
        for name, factor in self.parameters:
            v = factor * value
            if BY_FMI_NAME[name].kind == "Integer":
                v = int(round(v))
            out[name] = v
        return out


@dataclass(frozen=True)
class Sweep:
    path: Path
    name: str
    title: str
    scenario: Scenario
    base: dict                        # FMU start values of the base run
    design: str
    quantities: tuple[Quantity, ...]
    points: tuple[tuple[float, ...], ...]   # one tuple of quantity values per run
    metrics: tuple[str, ...]
    seed: int | None = None
    run_length: float | None = None   # s, instead of the scenario's duration

    @property
    def duration(self) -> float:
        return self.run_length if self.run_length is not None else self.scenario.duration

    @property
    def step(self) -> float:
        return self.scenario.step

    @property
    def drive(self) -> dict:
        return self.scenario.drive

    def start_values(self, index: int) -> dict:
        """FMU start values of run ``index``: the base, then each quantity's parameters."""
        sv = dict(self.base)
        for q, v in zip(self.quantities, self.points[index]):
            sv.update(q.start_values(v))
        return sv

    def digest(self) -> str:
        """Fingerprint of everything that determines the runs' results (not the file's text:
        comments and formatting do not count). A resumed sweep must have the same one."""
        definition = {
            "base": sorted(self.base.items()),
            "drive": {k: p.as_dict() for k, p in sorted(self.drive.items())},
            "duration": self.duration, "step": self.step,
            "quantities": [[q.name, list(q.parameters)] for q in self.quantities],
            "points": [list(p) for p in self.points],
        }
        text = json.dumps(definition, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------

def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _fail(path: Path, where: str, message: str) -> ScenarioError:
    return ScenarioError(f"{path.name}: {where}: {message}")


def _only(path, data: dict, allowed, where: str):
    for k in data:
        if k not in allowed:
            raise _fail(path, where, f"unknown key {k!r} (allowed: {', '.join(allowed)})")


def _parse_targets(path, where, params) -> tuple[tuple[str, float], ...]:
    if isinstance(params, list) and params and all(isinstance(p, str) for p in params):
        targets = [(p, 1.0) for p in params]
    elif isinstance(params, dict) and params and all(_is_number(f) for f in params.values()):
        targets = [(p, float(f)) for p, f in params.items()]
    else:
        raise _fail(path, f"{where} parameters", "must be a list of FMU parameter names (each "
                    "gets the value) or a table name -> factor (each gets factor x value), "
                    f"got {params!r}")
    for p, _ in targets:
        if p not in BY_FMI_NAME:
            raise _fail(path, f'{where} parameters "{p}"', "unknown parameter; the FMU's "
                        f"parameters are: {', '.join(BY_FMI_NAME)}")
        if BY_FMI_NAME[p].kind == "Boolean":
            raise _fail(path, f'{where} parameters "{p}"', "a Boolean parameter cannot be swept")
    return tuple(targets)


def _parse_quantity(path, i: int, q, design: str) -> Quantity:
    where = f"[[quantity]] #{i + 1}"
    if not isinstance(q, dict):
        raise _fail(path, where, "must be a table")
    _only(path, q, ("name", "unit", "parameters", "values", *DISTRIBUTIONS), where)
    targets = _parse_targets(path, where, q.get("parameters"))
    name = q.get("name", targets[0][0] if len(targets) == 1 else None)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name):
        raise _fail(path, f"{where} name", "must be a plain name (letters, digits, _ . + -); "
                    f"needed when the quantity sets several parameters, got {name!r}")
    where = f"[[quantity]] {name!r}"
    unit = q.get("unit", BY_FMI_NAME[targets[0][0]].unit if len(targets) == 1 else "")
    if not isinstance(unit, str):
        raise _fail(path, f"{where} unit", f"must be a string, got {unit!r}")
    given = [k for k in DISTRIBUTIONS if k in q]
    if design == "grid":
        if given:
            raise _fail(path, f"{where} {given[0]}", "a grid takes 'values'; distributions "
                        "belong to design = \"samples\"")
        values = q.get("values")
        if not (isinstance(values, list) and values and all(_is_number(v) for v in values)):
            raise _fail(path, f"{where} values", f"must be a non-empty list of numbers, got {values!r}")
        if len(set(values)) != len(values):
            raise _fail(path, f"{where} values", f"must be distinct, got {values!r}")
        for p, f in targets:
            if BY_FMI_NAME[p].kind == "Integer" and any(f * v != round(f * v) for v in values):
                raise _fail(path, f'{where} values', f"{p} is an integer parameter: factor x "
                            f"value must be whole, got {[f * v for v in values]}")
        return Quantity(name, unit, targets, values=tuple(float(v) for v in values))
    if "values" in q:
        raise _fail(path, f"{where} values", "samples take a distribution ("
                    + ", ".join(DISTRIBUTIONS) + "), not 'values'")
    if len(given) != 1:
        raise _fail(path, where, "give exactly one distribution: "
                    + "; ".join(f"{k} = {v}" for k, v in DISTRIBUTIONS.items()))
    kind = given[0]
    for p, _ in targets:
        if BY_FMI_NAME[p].kind != "Real":
            raise _fail(path, f'{where} parameters "{p}"', "only Real parameters can be sampled; "
                        "sweep an integer parameter on a grid")
    args = q[kind]
    if not (isinstance(args, list) and len(args) == 2 and all(_is_number(a) for a in args)):
        raise _fail(path, f"{where} {kind}", f"must be {DISTRIBUTIONS[kind]}, got {args!r}")
    a, b = map(float, args)
    if kind in ("uniform", "loguniform") and not a < b:
        raise _fail(path, f"{where} {kind}", f"needs low < high, got {args!r}")
    if kind == "loguniform" and not a > 0:
        raise _fail(path, f"{where} {kind}", f"needs low > 0, got {args!r}")
    if kind == "normal" and not b > 0:
        raise _fail(path, f"{where} {kind}", f"needs a standard deviation > 0, got {args!r}")
    return Quantity(name, unit, targets, distribution=(kind, a, b))


def latin_hypercube(quantities, n: int, seed: int) -> list[tuple[float, ...]]:
    """n points, one stratum per sample in every dimension (scipy's LatinHypercube, seeded),
    mapped through each quantity's distribution; drawn in a child process
    (``sweep_samples.py``: scipy.stats stays out of the sweep's client)."""
    from .samples import latin_hypercube as draw

    return draw([q.distribution for q in quantities], n, seed)


def _base_scenario(path, sw: dict, inline) -> Scenario:
    """The base scenario: the file [sweep] scenario names (relative to the sweep file), or the
    sweep file's own [base] table (a scenario file's tables under [base.*])."""
    base_file = sw.get("scenario")
    if inline is not None:
        if base_file is not None:
            raise _fail(path, "[sweep] scenario", "give the base scenario either as a file "
                        "([sweep] scenario) or inline ([base]), not both")
        if not isinstance(inline, dict):
            raise _fail(path, "base", "must be a table ([base] with [base.scenario], "
                        f"[base.parameters], [base.initial], [base.drive.*]), got {inline!r}")
        return parse(path, inline, table="base")
    if not isinstance(base_file, str):
        raise _fail(path, "[sweep] scenario", "must name the base scenario file (relative to "
                    f"this file), or give the scenario inline as [base]; got {base_file!r}")
    return load((path.parent / base_file).resolve())


def _base_values(path, scenario: Scenario, variant) -> dict:
    if variant is None:
        return dict(scenario.parameters)
    runs = {r.id: r for r in scenario.runs}
    if variant not in runs:
        where = "[base]" if scenario.path == path else scenario.path.name
        raise _fail(path, "[sweep] variant", f"{variant!r} is not a run of {where}; "
                    f"its runs are: {', '.join(runs)}")
    return dict(runs[variant].start_values)


def load_sweep(path) -> Sweep:
    """Read and check a sweep file; raise ScenarioError naming the file and key at fault."""
    path = Path(path)
    data = read_toml(path, "sweep")
    _only(path, data, ("sweep", "quantity", "base"), "top level")
    sw = data.get("sweep")
    if not isinstance(sw, dict):
        raise _fail(path, "top level", "missing table [sweep]")
    _only(path, sw, ("name", "title", "scenario", "variant", "duration", "design", "samples",
                     "seed", "metrics"), "[sweep]")
    name = sw.get("name", path.stem)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise _fail(path, "[sweep] name", f"must be a plain name, got {name!r}")
    title = sw.get("title", name)
    if not isinstance(title, str):
        raise _fail(path, "[sweep] title", f"must be a string, got {title!r}")
    scenario = _base_scenario(path, sw, data.get("base"))
    base = _base_values(path, scenario, sw.get("variant"))
    run_length = sw.get("duration")
    if run_length is not None:
        n = run_length / scenario.step if _is_number(run_length) and run_length > 0 else 0.5
        if abs(n - round(n)) > 1e-9 * max(n, 1) or round(n) < 1:
            raise _fail(path, "[sweep] duration", f"must be a positive whole number of the "
                        f"scenario's steps ({scenario.step:g} s), got {run_length!r}")
        run_length = float(run_length)
    design = sw.get("design", "grid")
    if design not in DESIGNS:
        raise _fail(path, "[sweep] design", f"must be one of {', '.join(DESIGNS)}, got {design!r}")
    metrics = sw.get("metrics", list(sweep_metrics.METRICS))
    if not (isinstance(metrics, list) and metrics and all(m in sweep_metrics.METRICS for m in metrics)):
        raise _fail(path, "[sweep] metrics", f"must be a list of metric names ({', '.join(sweep_metrics.METRICS)}), "
                    f"got {metrics!r}")
    qs = data.get("quantity")
    if not (isinstance(qs, list) and qs):
        raise _fail(path, "[[quantity]]", "no swept quantity: add one or more [[quantity]] tables")
    quantities = tuple(_parse_quantity(path, i, q, design) for i, q in enumerate(qs))
    names = [q.name for q in quantities]
    if len(set(names)) != len(names):
        raise _fail(path, "[[quantity]] name", f"names must be distinct, got {names}")
    written = [p for q in quantities for p, _ in q.parameters]
    if len(set(written)) != len(written):
        raise _fail(path, "[[quantity]] parameters", f"a parameter is set by two quantities: {written}")
    seed = None
    if design == "grid":
        for k in ("samples", "seed"):
            if k in sw:
                raise _fail(path, f"[sweep] {k}", "only for design = \"samples\"")
        points = list(itertools.product(*(q.values for q in quantities)))
    else:
        n, seed = sw.get("samples"), sw.get("seed")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise _fail(path, "[sweep] samples", f"must be a positive integer, got {n!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise _fail(path, "[sweep] seed", f"must be an integer (the samples are reproducible), got {seed!r}")
        if n > MAX_RUNS:
            raise _fail(path, "[sweep] samples", f"at most {MAX_RUNS}")
        points = latin_hypercube(quantities, n, seed)
    if len(points) > MAX_RUNS:
        raise _fail(path, "[[quantity]]", f"{len(points)} runs: at most {MAX_RUNS}")
    sweep = Sweep(path, name, title, scenario, base, design, quantities, tuple(points),
                  tuple(metrics), seed, run_length)
    return sweep
