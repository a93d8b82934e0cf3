"""Benchmark: `crane-scenarios run --all` — the six cases x three variants, their six
inelastic references and the three validation runs (27 runs of 60 s through the FMU with
fmpy), the 33 figures and the report — timed end to end.

    python benchmarks/bench_scenarios.py [--repeat N] [--jobs N] [--keep DIR]

Goal 20 s, limit 2 minutes on a 2-core machine. The FMU is built (if missing or stale)
before the clock starts, so the figure is the scenario run itself; the first run's build
time, if any, is printed separately. Prints numbers; asserts nothing.
"""
from __future__ import annotations

from record import Recorder  # first: it notes the load before the benchmark
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOAL, LIMIT = 20.0, 120.0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3, help="timed runs (default 3)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--keep", type=Path, default=None, help="leave the last output folder here")
    args = p.parse_args(argv)

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)]
                                        + [x for x in env.get("PYTHONPATH", "").split(os.pathsep) if x])
    sys.path[:0] = [str(ROOT)]
    from crane_scenarios.common.fmus import ensure_fmu

    t = time.perf_counter()
    fmu = ensure_fmu(progress=lambda msg: print(msg, flush=True))
    print(f"FMU ready: {fmu} ({time.perf_counter() - t:.1f} s)")
    print(f"machine: {os.cpu_count()} CPU core(s); Python {sys.version.split()[0]}")

    work = Path(tempfile.mkdtemp(prefix="bench_scenarios_"))
    cmd = [sys.executable, "-m", "crane_scenarios", "run", "--all", "-q", "--out", str(work / "results")]
    if args.jobs:
        cmd += ["--jobs", str(args.jobs)]
    times = []
    try:
        for i in range(args.repeat):
            t = time.perf_counter()
            proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
            dt = time.perf_counter() - t
            if proc.returncode != 0:
                print(proc.stdout + proc.stderr, file=sys.stderr)
                return 1
            times.append(dt)
            print(f"run {i + 1}: {dt:.1f} s wall  ({proc.stdout.strip()})", flush=True)
        best = min(times)
        verdict = "within the goal" if best <= GOAL else ("within the limit" if best <= LIMIT else "OVER THE LIMIT")
        print(f"crane-scenarios run --all: best {best:.1f} s, median {sorted(times)[len(times) // 2]:.1f} s "
              f"of {len(times)} (goal {GOAL:.0f} s, limit {LIMIT:.0f} s: {verdict})")
        rec = Recorder("bench_scenarios", "crane-scenarios run --all, the whole paper")
        rec.table(f"crane-scenarios run --all (27 runs of 60 s, the figures, the report, the "
                  f"animation) on {args.jobs or os.cpu_count()} process(es)",
                  ["repetition", "wall (s)"], [[i + 1, round(t, 1)] for i, t in enumerate(times)],
                  f"Best {best:.1f} s (goal {GOAL:.0f} s, limit {LIMIT:.0f} s: {verdict}).")
        rec.write()
        if args.keep:
            if args.keep.exists():
                shutil.rmtree(args.keep)
            shutil.copytree(work / "results", args.keep)
            print(f"output kept in {args.keep}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
