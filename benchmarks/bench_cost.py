"""Benchmark: what a communication step costs (issue 19), the standalone FMU (FMI 2.0) in a
C host (tests/c_host/standalone_host2.c), all rows in one run.

    python benchmarks/bench_cost.py [--out DIR] [--repeat N] [--compare FMU] [--results FILE]

Rows, 60 s of the paper's baseline crane under its girder travel (0 -> 0.133 m/s over
0-15 s, cruise, back to 0 at 60 s, from equilibrium):

- 10 ms, the inputs held over each step (they change at 2 of 6,000 points);
- 1 ms, the same scripted inputs (held between their corners);
- 1 ms, closed-loop-like: the same plus a ripple of 1e-3 m/s2 * sin(7 t), so the inputs
  change at every point, as a controller's would.

Per row: the host's own clock around its step loop (fmi2SetReal of the 3 inputs,
fmi2DoStep, fmi2GetReal of every output), best of N; the real-time factor; the ratio to
the 10-ms row. With --compare, the same rows for another build of the FMU (e.g. one built
from an older commit) in the same run, taking turns with this build in every repetition, and
the speed-up against it. The numbers are printed, appended as text to --results (default
benchmarks/results/bench_cost.txt) and written as benchmarks/results/bench_cost.json (the
documentation's performance page renders it), with machine, date and load. Asserts nothing.
"""
from __future__ import annotations

from record import Recorder  # first: it notes the load before the benchmark
import argparse
import datetime
import math
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
for p in (ROOT, ROOT / "src", ROOT / "tests"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from crane_build import cli  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from crane_build.standalone import FMI2_FILENAME  # noqa: E402
from support.standalone import (GIRDER_TRAVEL, INPUT_NAMES, OUTPUT_NAMES, accel_of,  # noqa: E402
                                compile_linux_host, parse_host, write_inputs)

T_END = 60.0
ROWS = (("10 ms, inputs held", 0.01, False), ("1 ms, scripted inputs", 0.001, False),
        ("1 ms, inputs changed at every point", 0.001, True))


def inputs(dt: float, ripple: bool) -> np.ndarray:
    accel = accel_of(GIRDER_TRAVEL)
    rows = []
    for k in range(round(T_END / dt)):
        a = list(accel(k * dt))
        if ripple:
            a[0] += 1e-3 * math.sin(7.0 * k * dt)
        rows.append(a)
    return np.array(rows)


def host_args(md, folder, csv, dt) -> list[str]:
    by_name = {v.name: v for v in md.modelVariables}
    return ["--dir", folder, "--id", md.coSimulation.modelIdentifier, "--token", md.guid,
            "--outputs", ",".join(str(by_name[n].valueReference) for n in OUTPUT_NAMES),
            "--inputs-vr", ",".join(str(by_name[n].valueReference) for n in INPUT_NAMES),
            "--inputs", str(csv), "--stop", repr(T_END), "--step", repr(dt)]


def time_fmus(host: Path, fmus: dict, work: Path, csvs: dict, repeat: int) -> dict:
    """{name: [best step-loop seconds per row]}; the FMUs take turns in every repetition of
    every row, so that a change of the machine's load reaches them alike."""
    prepared = {}
    for i, (name, fmu) in enumerate(fmus.items()):
        md = read_model_description(str(fmu))
        prepared[name] = (md, extract(str(fmu), str(work / f"fmu{i}")))
    best = {name: [math.inf] * len(ROWS) for name in fmus}
    for r, (label, dt, _) in enumerate(ROWS):
        for _ in range(repeat):
            for name, (md, folder) in prepared.items():
                done = subprocess.run([str(host), *host_args(md, folder, csvs[label], dt)],
                                      capture_output=True, text=True, timeout=900)
                if done.returncode != 0:
                    sys.exit(f"{name} {label} failed:\n{done.stderr[-2000:]}")
                t = float(parse_host(done.stdout)[1]["STEP_SECONDS"][0])
                best[name][r] = min(best[name][r], t)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=cli.DEFAULT_OUT,
                        help="folder of the built FMUs (built there if missing or stale)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--compare", type=Path, help="another build of the standalone FMU")
    parser.add_argument("--results", type=Path, default=ROOT / "benchmarks" / "results" / "bench_cost.txt")
    args = parser.parse_args(argv)
    fmu = args.out / FMI2_FILENAME
    if cli.is_stale(fmu):
        cli.build(args.out)
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_cost_") as tmp:
        work = Path(tmp)
        host = compile_linux_host(2, work / "standalone_host2")
        csvs = {label: write_inputs(work / f"in{i}.csv", inputs(dt, ripple))
                for i, (label, dt, ripple) in enumerate(ROWS)}
        fmus = {"this build": fmu, **({"compared": args.compare} if args.compare else {})}
        runs = time_fmus(host, fmus, work, csvs, args.repeat)
    lines = [f"bench_cost {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
             f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores), "
             f"load {load_before[0]:.2f} before, {os.getloadavg()[0]:.2f} after; best of {args.repeat}",
             f"60 s of the baseline crane, standalone FMU (FMI 2.0) in a C host"]
    for name, times in runs.items():
        lines.append(f"{name}:")
        for (label, dt, _), t in zip(ROWS, times):
            lines.append(f"  {label:38s} {t:7.3f} s  {T_END / t:7.0f} x real time  "
                         f"{1e6 * t * dt / T_END:6.2f} us/step  {t / times[0]:5.2f} x the 10-ms row")
    if args.compare:
        for (label, _, _), new, old in zip(ROWS, runs["this build"], runs["compared"]):
            lines.append(f"  speed-up, {label}: {old / new:.2f}")
    text = "\n".join(lines)
    print(text)
    record(runs, args)
    args.results.parent.mkdir(parents=True, exist_ok=True)
    with args.results.open("a") as f:
        f.write(text + "\n\n")
    print(f"(appended to {args.results})")
    return 0


def record(runs: dict, args) -> None:
    rec = Recorder("bench_cost", "What a communication step costs: the standalone FMU (FMI 2.0) "
                   "in a C host, 60 s of the baseline crane")
    rows = []
    for name, times in runs.items():
        for (label, dt, _), t in zip(ROWS, times):
            rows.append([name, label, round(t, 3), round(T_END / t), round(1e6 * t * dt / T_END, 2),
                         round(t / times[0], 2)])
    notes = f"Best of {args.repeat}; the host's clock around its step loop (set inputs, step, get outputs)."
    if args.compare:
        speedups = ", ".join(f"{label}: {old / new:.2f}" for (label, _, _), new, old
                             in zip(ROWS, runs["this build"], runs["compared"]))
        notes += f" Speed-up against the compared build ({args.compare.name}): {speedups}."
    rec.table("60 s of the baseline crane under its girder travel", ["build", "run", "wall (s)",
              "x real time", "us per step", "x the 10-ms row"], rows, notes)
    rec.write()


if __name__ == "__main__":
    sys.exit(main())
