"""Closed-loop scenarios: anti-sway control of a move, compared three ways, on crane variants.

A closed-loop scenario file (``scenarios/closed_loop/*.toml``) names one move (girder travel
or trolley traverse, a distance from rest in static equilibrium), the controller's limits,
and the crane variants (baseline, soft rope, soft girder). Every variant runs with the
controller FMU in each mode (trapezoid = open loop at the limits, zvd, lqr), the controller
designed once on the rigid crane; with ``elastic_design = true`` also an LQR designed on
the variant's own elastic linearization (its N, M, EA, EI). Runs go through the fmpy master
(``closed_loop.run_fmpy``, libcosim's Jacobi order).

Measured per run (``measure``): arrival (the drive first within 1 cm of the target and
staying there), residual swing (max |theta| of both ropes in the move's plane over the 20 s
after arrival), late swing (the same over the last 10 s of those 20: the oscillation left,
without the cargo's lean while it is positioned), late oscillation (half the peak-to-peak
range of each angle over those 10 s: the swing about where the rope hangs, without its
static angle, which an elastic girder's sag makes non-zero), final position error,
largest |a| and |v|. Written: one CSV per run, the
figures (swing and position against time per variant, a bar chart of residual swing), and
``closed_loop.md`` with the tables and the finding (degradation of each controller on the
soft variants relative to the baseline; whether the elastic design recovers it).
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from . import master as closed_loop
from .moves import ELASTIC, MODES, MOVES
from ..common.fmus import CONTROLLER, CRANE, ensure_fmus
from ..common.output import staged
from ..common.scenario import ScenarioError

# the shipped closed-loop scenarios, relative to the clone's root (the working folder)
SCENARIO_DIR = Path("scenarios") / "closed_loop"
ARRIVAL_TOLERANCE = 0.01   # m
RESIDUAL_WINDOW = 20.0     # s


@dataclass(frozen=True)
class Variant:
    id: str
    label: str
    crane: dict


@dataclass(frozen=True)
class ClosedLoopScenario:
    name: str
    path: Path
    title: str
    move: str
    distance: float
    duration: float
    step: float
    crane: dict
    controller: dict
    variants: tuple
    elastic_design: bool

    @property
    def target(self) -> float:
        from crane import Parameters
        p = Parameters.from_fmi(self.crane)
        return (p.Y0 if self.move == "girder" else p.X1_0) + self.distance

    def runs(self):
        """(variant, mode, crane start values, controller start values) of every run."""
        from crane import Parameters
        drive, target, starts, _ = MOVES[self.move]
        base_controller = {**self.controller, target: self.target, "mode": 0}
        if self.move == "girder":
            base_controller.setdefault("target.x", Parameters.from_fmi(self.crane).X1_0)
        # the design model starts where the crane does
        for name in starts:
            base_controller[f"design.{name}"] = Parameters.from_fmi(self.crane).to_fmi()[name]
        for v in self.variants:
            crane = {**self.crane, **v.crane}
            for mode, number in MODES.items():
                yield v, mode, crane, {**base_controller, "mode": number}
            if self.elastic_design:
                design = {f"design.{k}": x for k, x in Parameters.from_fmi(crane).to_fmi().items()
                          if not k.startswith("init.")}
                yield v, ELASTIC, crane, {**base_controller, **design, "mode": MODES["lqr"]}


def _table(data, key, where):
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: [{key}] must be a table")
    return dict(value)


def load(path) -> ClosedLoopScenario:
    path = Path(path)
    where = path.name
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ScenarioError(f"{where}: {e}") from None
    s = _table(data, "scenario", where)
    move = s.get("move")
    if move not in MOVES:
        raise ScenarioError(f"{where}: [scenario] move: must be one of {', '.join(MOVES)}, got {move!r}")
    numbers = {}
    for key in ("distance", "duration", "step"):
        x = s.get(key)
        if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x) or (key != "distance" and x <= 0):
            raise ScenarioError(f"{where}: [scenario] {key}: must be a finite number"
                                + (" > 0" if key != "distance" else "") + f", got {x!r}")
        numbers[key] = float(x)
    variants = []
    for i, v in enumerate(data.get("variant", [])):
        if not isinstance(v, dict) or "label" not in v:
            raise ScenarioError(f"{where}: [[variant]] {i + 1}: needs a label")
        variants.append(Variant(v.get("id", f"v{i + 1}"), str(v["label"]), _table(v, "crane", f"{where}: [[variant]] {i + 1}")))
    if not variants:
        raise ScenarioError(f"{where}: no [[variant]]")
    sc = ClosedLoopScenario(path.stem, path, str(s.get("title", path.stem)), move, numbers["distance"],
                            numbers["duration"], numbers["step"], _table(data, "crane", where),
                            _table(data, "controller", where), tuple(variants),
                            bool(s.get("elastic_design", False)))
    _check_parameters(sc, where)
    return sc


def _check_parameters(sc, where):
    from crane import ParameterError, Parameters
    from crane.control import VARIABLES
    names = {v.name for v in VARIABLES if v.causality != "output"}
    for key in sc.controller:
        if key not in names:
            raise ScenarioError(f'{where}: [controller] "{key}": unknown controller variable')
    for v in sc.variants:
        try:
            Parameters.from_fmi({**sc.crane, **v.crane}).validate()
        except ParameterError as e:
            raise ScenarioError(f"{where}: variant {v.label!r}: {e}") from None


# --------------------------------------------------------------------------- measures

def measure(r, move: str, target: float) -> dict:
    """Arrival (s, or nan if never), residual swing, late swing and late oscillation (rad),
    final error (m), largest |a| (controller outputs) and |v| of the run r (a closed_loop
    result); see the module doc."""
    drive, _, _, angles = MOVES[move]
    far = np.abs(r[drive] - target) > ARRIVAL_TOLERANCE
    i = int(np.nonzero(far)[0][-1]) + 1 if far.any() else 0
    out = {"final_error": float(abs(r[drive][-1] - target)),
           "max_a": float(max(np.max(np.abs(r[f"controller.{n}"])) for n in closed_loop.COMMANDS)),
           "max_v": float(max(np.max(np.abs(r[n])) for n in ("girder.speed", "trolley1.speed", "trolley2.speed")))}
    if i >= len(r) or r["time"][-1] < r["time"][i] + RESIDUAL_WINDOW - 1e-9:
        return {**out, "arrival": math.nan, "residual": math.nan, "late": math.nan, "oscillation": math.nan}
    t = r["time"][i]
    window = (r["time"] >= t) & (r["time"] <= t + RESIDUAL_WINDOW + 1e-9)
    late = window & (r["time"] >= t + RESIDUAL_WINDOW / 2)
    return {**out, "arrival": float(t),
            "residual": float(max(np.max(np.abs(r[a][window])) for a in angles)),
            "late": float(max(np.max(np.abs(r[a][late])) for a in angles)),
            "oscillation": float(max(np.ptp(r[a][late]) / 2 for a in angles))}


# --------------------------------------------------------------------------- running

def _run_job(fmus, sc, variant, mode, crane, controller, csv_path):
    from fmpy.util import write_csv
    try:
        r = closed_loop.run_fmpy(*fmus, crane, controller, sc.duration, sc.step)
    except Exception as e:  # fmpy's exceptions do not pickle back from a worker process
        raise RuntimeError(f"{sc.path.name}: {variant.label}, {mode}: {type(e).__name__}: {e}") from None
    write_csv(str(csv_path), r)
    return variant.id, mode, measure(r, sc.move, sc.target), csv_path


def run(paths, out="results-closed-loop", fmus=None, workers=None, progress=print) -> Path:
    """Run closed-loop scenario files; write CSVs, figures and closed_loop.md into out."""
    t0 = time.perf_counter()
    scenarios = [load(p) for p in paths]
    fmus = tuple(Path(f) for f in fmus) if fmus else ensure_fmus((CRANE, CONTROLLER), progress)
    out = Path(out).resolve()
    with staged(out, "closed_loop.md") as staging:
        measured = {}
        workers = workers or min(os.cpu_count() or 1, 4)
        with ProcessPoolExecutor(max_workers=workers) as pool:
            jobs = []
            for sc in scenarios:
                (staging / sc.name).mkdir()
                for v, mode, crane, controller in sc.runs():
                    csv = staging / sc.name / f"{v.id}_{mode}.csv"
                    jobs.append((sc, pool.submit(_run_job, fmus, sc, v, mode, crane, controller, csv)))
            for sc, job in jobs:
                vid, mode, m, csv = job.result()
                measured.setdefault(sc.name, {})[vid, mode] = m
                progress(f"{sc.name}: {vid} {mode}: arrival {m['arrival']:.2f} s, residual {m['residual']:.3g} rad")
        from . import report
        for sc in scenarios:
            report.figures(sc, staging / sc.name)
        animation = _animation(scenarios[0], staging, progress)
        report.write(staging / "closed_loop.md", scenarios, measured, fmus, time.perf_counter() - t0,
                     animation=animation)
    return out


ANIMATION = dict(fps=5, duration=9.0)   # 45 frames of two cranes: about 2-3 s to render


def _crane(sc: ClosedLoopScenario, v: Variant) -> dict:
    """The FMU parameters of variant v's crane (name -> value)."""
    from crane import Parameters

    return Parameters.from_fmi({**sc.crane, **v.crane}).to_fmi()


def _animation(sc: ClosedLoopScenario, staging: Path, progress) -> str:
    """The first variant under the trapezoid and under the LQR, side by side, as a GIF; its
    path in the output folder."""
    from ..common.animate import Geometry, animate

    v = sc.variants[0]
    t0 = time.perf_counter()
    geometry = Geometry.of(_crane(sc, v))
    animate([staging / sc.name / f"{v.id}_{mode}.csv" for mode in ("trapezoid", "lqr")],
            staging / sc.name / "animation.gif", titles=[f"{v.id}: trapezoid", f"{v.id}: LQR"],
            geometry=[geometry, geometry], progress=False, **ANIMATION)
    progress(f"animation of {sc.name}: {v.label}, trapezoid and LQR ({time.perf_counter() - t0:.1f} s)")
    return f"{sc.name}/animation.gif"


def run_parameters(csv) -> dict | None:
    """The crane's FMU parameters of a run written by :func:`run` (``<scenario>/<variant>_<mode>.csv``
    of a shipped closed-loop scenario); None if the CSV is not such a run."""
    csv = Path(csv)
    for path in shipped():
        sc = load(path)
        if sc.name == csv.parent.name:
            for v in sc.variants:
                if csv.stem.startswith(v.id + "_") and csv.stem[len(v.id) + 1:] in (*MODES, ELASTIC):
                    return _crane(sc, v)
    return None


def shipped() -> list[Path]:
    return sorted(SCENARIO_DIR.glob("*.toml"))
