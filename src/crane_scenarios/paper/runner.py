"""Running scenarios through the FMU with fmpy, on all CPU cores, into an output folder.

One function, :func:`simulate_run`, runs one run of a scenario (a variant or its reference)
through the FMU. :func:`run` runs many scenarios: it builds the FMU if it is missing or
stale, spreads the runs over a process pool, draws each scenario's figures as soon as its
runs are done, evaluates the findings and writes the report, into a staged output folder
(:mod:`crane_scenarios.common.output`).
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy.util import write_csv

from crane.outputs import OUTPUT_NAMES

from ..common.drives import input_signal
from ..common.fmus import ensure_fmu
from ..common.output import check_target, staged

MANIFEST = "manifest.json"


class RunnerError(RuntimeError):
    """The FMU could not be built or a run failed; the message says which."""


# --------------------------------------------------------------------------- one run

_MODEL_DESCRIPTIONS: dict = {}


def simulate_run(fmu, start_values: dict, drive, duration: float, step: float) -> np.ndarray:
    """Run the FMU (a .fmu file or an extracted FMU folder) with fmpy for one parameter set.

    start_values: FMU parameter name -> value; drive: drive name -> Profile, or the input
    table ``drives.input_signal`` made of it. The drive accelerations go in as fmpy's input
    table on the communication grid, so that over each step [t_k, t_k + step] exactly the
    acceleration a(t_k) is applied (see drives.py).
    Returns fmpy's structured array: 'time' and every output of the FMU.
    """
    from fmpy import read_model_description, simulate_fmu

    key = str(fmu)
    md = _MODEL_DESCRIPTIONS.get(key)
    if md is None:
        md = _MODEL_DESCRIPTIONS[key] = read_model_description(key)
    return simulate_fmu(
        key, model_description=md, validate=False, fmi_type="CoSimulation",
        start_time=0.0, stop_time=duration, step_size=step, output_interval=step,
        start_values=dict(start_values),
        input=input_signal(drive, duration, step) if isinstance(drive, dict) else drive,
        output=list(OUTPUT_NAMES),
    )


# --------------------------------------------------------------------------- workers

def _run_job(fmu_dir, scenario, run, inputs, csv_path):
    t0 = time.perf_counter()
    try:
        result = simulate_run(fmu_dir, run.start_values, inputs, scenario.duration, scenario.step)
    except Exception as e:  # fmpy raises on FMI errors; say which run failed
        raise RunnerError(f"{scenario.name}, {run.label}: the FMU run failed: {e}") from None
    # keep only plain float fields (fmpy's array may carry its own dtype details)
    result = np.asarray(result).astype([(n, float) for n in result.dtype.names])
    write_csv(csv_path, result)  # every double in full: reads back bit-identical (read_csv)
    return scenario.name, run.id, result, time.perf_counter() - t0


def _figures_job(scenario, results, out_dir):
    from . import figures

    t0 = time.perf_counter()
    paths = figures.draw(scenario, results, out_dir)
    return scenario.name, [p.name for p in paths], time.perf_counter() - t0


# --------------------------------------------------------------------------- many runs

@dataclass
class Outcome:
    out: Path
    results: dict          # scenario name -> {run id: structured array}
    measured: dict         # scenario name -> (Scenario, {run id: RunMetrics})
    findings: list         # [(Finding, Result)]
    seconds: float


ANIMATION = dict(fps=5, duration=12.0)   # 60 frames: about 2 s to render, 0.3 MB


def _animation(s, staging: Path, progress) -> str | None:
    """The first variant of scenario s as an animation next to its CSV; its path in the
    output folder (None for a scenario without variants)."""
    from ..common.animate import Geometry, animate

    if not s.variants:
        return None
    r = s.variants[0]
    t0 = time.perf_counter()
    animate(staging / s.name / f"{r.id}.csv", staging / s.name / "animation.gif",
            titles=[f"{s.name}: {r.label}"], geometry=[Geometry.of(r.parameters().to_fmi())],
            progress=False, **ANIMATION)
    progress(f"animation of {s.name}: {r.label} ({time.perf_counter() - t0:.1f} s)")
    return f"{s.name}/animation.gif"


def run_parameters(csv) -> dict | None:
    """The FMU parameters of the run written to ``csv`` in an output folder of :func:`run`
    (name -> value), from its scenario file named in the folder's manifest; None if the
    CSV is not such a run."""
    from ..common.scenario import load

    csv = Path(csv).resolve()
    scenario_folder = csv.parent
    manifest = scenario_folder.parent / MANIFEST   # the output folder's
    if not manifest.is_file():
        return None
    entry = json.loads(manifest.read_text()).get("scenarios", {}).get(scenario_folder.name)
    if not entry or not Path(entry["file"]).is_file():
        return None
    return next((r.parameters().to_fmi() for r in load(entry["file"]).runs if r.id == csv.stem), None)


def run(scenarios, out="results", fmu=None, workers=None, progress=print) -> Outcome:
    """Run every run of every scenario through the FMU and write the output folder."""
    from . import findings as findings_mod
    from . import metrics, report

    t_start = time.perf_counter()
    out = Path(out).resolve()
    check_target(out, MANIFEST)
    fmu_path = ensure_fmu(fmu, progress)
    workers = workers or min(os.cpu_count() or 1, 8)
    unpacked = Path(tempfile.mkdtemp(prefix="crane-scenarios-fmu-"))
    try:
        from fmpy import extract

        extract(str(fmu_path), str(unpacked))
        with staged(out, MANIFEST) as staging:
            jobs = []
            for s in scenarios:
                (staging / s.name).mkdir()
                # elastic runs first: they take longest, the rigid references fill the gaps
                for r in sorted(s.runs, key=lambda r: r.reference):
                    jobs.append((s, r))
            jobs.sort(key=lambda j: j[1].reference)
            total = len(jobs)
            progress(f"running {total} runs of {len(scenarios)} scenario(s) through "
                     f"{fmu_path.name} with fmpy on {workers} process(es)")
            results = {s.name: {} for s in scenarios}
            by_name = {s.name: s for s in scenarios}
            done = 0
            figure_files = {}
            with ProcessPoolExecutor(max_workers=workers) as pool:
                # the input tables are made here: the profiles are registered in this process
                inputs = {s.name: input_signal(s.drive, s.duration, s.step) for s in scenarios}
                pending = {pool.submit(_run_job, str(unpacked), s, r, inputs[s.name],
                                       str(staging / s.name / f"{r.id}.csv")): ("run", s.name)
                           for s, r in jobs}
                while pending:
                    finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        kind, name = pending.pop(fut)
                        try:
                            value = fut.result()
                        except BaseException:
                            for other in pending:
                                other.cancel()
                            raise
                        if kind == "run":
                            sname, rid, result, secs = value
                            results[sname][rid] = result
                            done += 1
                            s = by_name[sname]
                            label = next(r.label for r in s.runs if r.id == rid)
                            progress(f"[{done:>{len(str(total))}}/{total}] {sname}: {label} "
                                     f"({secs:.1f} s)")
                            if len(results[sname]) == len(s.runs):
                                pending[pool.submit(_figures_job, s, results[sname],
                                                    str(staging / sname))] = ("figures", sname)
                        else:
                            sname, files, secs = value
                            figure_files[sname] = files
                            progress(f"figures of {sname}: {len(files)} PNG ({secs:.1f} s)")
            measured = {s.name: (s, metrics.measure(s, results[s.name])) for s in scenarios}
            evaluated = findings_mod.evaluate(measured)
            animation = _animation(scenarios[0], staging, progress)
            seconds = time.perf_counter() - t_start
            report.write(staging / "report.md", scenarios, measured, evaluated,
                         fmu_path=fmu_path, seconds=seconds, animation=animation)
            manifest = {
                "tool": "crane-scenarios",
                "fmu": str(fmu_path),
                "scenarios": {s.name: {"file": str(s.path), "runs": [f"{s.name}/{r.id}.csv" for r in s.runs],
                                       "figures": [f"{s.name}/{f}" for f in figure_files.get(s.name, [])]}
                              for s in scenarios},
                "animation": animation,
                "findings": {f.id: (None if r.holds is None else bool(r.holds)) for f, r in evaluated},
                "seconds": round(seconds, 2),
                "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
            }
            (staging / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    finally:
        shutil.rmtree(unpacked, ignore_errors=True)
    return Outcome(out, results, measured, evaluated, time.perf_counter() - t_start)
