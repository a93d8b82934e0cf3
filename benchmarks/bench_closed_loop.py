"""Benchmark: the closed-loop baseline move (6-m girder travel under LQR, 45 s at 10 ms)
through libcosim, through the fmpy master and in a plain C host, against the crane FMU
alone in the same master, in the same process (the standalone FMUs: C, no Python).

    python benchmarks/bench_closed_loop.py [--repeat N] [--out FILE]

Runs (best of N each): the crane FMU alone in the fmpy master's calls and bookkeeping, fed
the closed loop's recorded commands (what the crane costs without the controller); the
controller FMU's own calls alone, fed the crane's recorded outputs; the closed loop with the
fmpy master; the crane alone in libcosim (zero input, the same observer); the closed loop
in libcosim from its system structure file; in the C host ``benchmarks/closed_loop_host.c``
(compiled with the FMUs' zig), the crane alone fed the recorded commands and the closed loop,
each the best of N runs of its step loop. Prints wall times, real-time factors and the
controller's added cost relative to the crane's (goal: at most 5 % in libcosim and in the C
host), appends them as text to FILE (default ``benchmarks/results/closed_loop.txt``) and
writes them as ``benchmarks/results/bench_closed_loop.json`` (the documentation's
performance page renders it), with the machine, the date and the load. Exit status 1 if the
goal is missed.
"""
from __future__ import annotations

from record import Recorder  # first: it notes the load before the benchmark
import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from crane_scenarios.closed_loop import master as closed_loop  # noqa: E402
from crane_scenarios.common.fmus import ensure_fmus  # noqa: E402

DURATION, STEP = 45.0, 0.01
START = {"mode": 1, "target.y": 6.0, "target.x": 4.0}


def crane_alone_fmpy(crane_fmu, commands) -> float:
    """The crane in the fmpy master's calls and bookkeeping (raw FMI functions on
    preallocated arrays, as closed_loop.run_fmpy), fed the closed loop's recorded commands."""
    import numpy as np
    s = closed_loop._Slave(crane_fmu, "crane", {}, 0.0)
    try:
        names = [v.name for v in s.md.modelVariables if v.causality == "output"]
        get_y, y = closed_loop._buffer(s, names)
        set_u, u = closed_loop._buffer(s, closed_loop.COMMANDS)
        c, do_step, get, put = s.fmu.component, s.fmu.fmi2DoStep, s.fmu.fmi2GetReal, s.fmu.fmi2SetReal
        rows = np.empty((len(commands), 1 + len(names) + 3))
        t0 = time.perf_counter()
        for k, command in enumerate(commands):
            do_step(c, k * STEP, STEP, 1)
            get(c, *get_y)
            u[:] = command
            put(c, *set_u)
            row = rows[k]
            row[0] = (k + 1) * STEP
            row[1:1 + len(y)] = y
            row[1 + len(y):] = u
        return time.perf_counter() - t0
    finally:
        s.free()


def controller_alone_fmpy(controller_fmu, inputs) -> float:
    """The controller's own FMI calls per step (fmi2SetReal of its inputs, fmi2DoStep,
    fmi2GetReal of its outputs), fed the crane's recorded outputs."""
    s = closed_loop._Slave(controller_fmu, "controller", START, 0.0)
    try:
        set_m, m = closed_loop._buffer(s, closed_loop.MEASURED)
        get_u, _ = closed_loop._buffer(s, closed_loop.COMMANDS)
        c, do_step, get, put = s.fmu.component, s.fmu.fmi2DoStep, s.fmu.fmi2GetReal, s.fmu.fmi2SetReal
        t0 = time.perf_counter()
        for k, y in enumerate(inputs):
            m[:] = y
            put(c, *set_m)
            do_step(c, k * STEP, STEP, 1)
            get(c, *get_u)
        return time.perf_counter() - t0
    finally:
        s.free()


def crane_alone_libcosim(crane_fmu, tmp) -> float:
    """The crane alone in libcosim, with the same observer as the closed loop's run."""
    from fmpy import read_model_description
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    names = [v.name for v in read_model_description(str(crane_fmu)).modelVariables if v.causality == "output"]
    ex = CosimExecution.from_step_size(step_size=round(STEP * 1e9))
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=str(crane_fmu), instance_name="crane"))
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(i)}
    observer = CosimObserver.create_time_series(buffer_size=int(DURATION / STEP) + 10)
    ex.add_observer(observer)
    for n in names:
        observer.start_time_series(i, refs[n], CosimVariableType.REAL)
    t0 = time.perf_counter()
    assert ex.simulate_until(target_time=round(DURATION * 1e9))
    return time.perf_counter() - t0


def c_host(crane_fmu, controller_fmu, commands, repeat, tmp) -> tuple[float, float]:
    """(crane alone, closed loop): the C host's best step-loop seconds of each (repeat rounds
    of both, each the best of 3 runs in one process)."""
    from fmpy import extract, read_model_description
    from crane import toolchain
    from crane_build.standalone import fmi_headers
    host = toolchain.compile_executable(toolchain.LINUX, [ROOT / "benchmarks" / "closed_loop_host.c"],
                                        [fmi_headers()], Path(tmp) / "closed_loop_host", ("-std=c99", "-ldl"))
    mds = [read_model_description(str(f)) for f in (crane_fmu, controller_fmu)]
    dirs = [extract(str(f), str(Path(tmp) / n)) for f, n in ((crane_fmu, "crane"), (controller_fmu, "ctl"))]
    vr = [{v.name: v.valueReference for v in md.modelVariables} for md in mds]
    csv = Path(tmp) / "commands.csv"
    csv.write_text("".join(",".join(repr(float(x)) for x in row) + "\n" for row in commands))
    common = ["--crane", dirs[0], mds[0].coSimulation.modelIdentifier, mds[0].guid,
              "--measured", ",".join(str(vr[0][n]) for n in closed_loop.MEASURED),
              "--commands-vr", ",".join(str(vr[0][n]) for n in closed_loop.COMMANDS),
              "--stop", repr(DURATION), "--step", repr(STEP), "--repeat", "3"]
    loop = ["--controller", dirs[1], mds[1].coSimulation.modelIdentifier, mds[1].guid,
            "--ctl-measured", ",".join(str(vr[1][n]) for n in closed_loop.MEASURED),
            "--ctl-commands", ",".join(str(vr[1][n]) for n in closed_loop.COMMANDS)]
    for name, value in START.items():
        loop += ["--int" if name == "mode" else "--real", "controller", f"{vr[1][name]}={float(value)!r}"]
    seconds = [float("inf"), float("inf")]
    for _ in range(repeat):     # alternately, so that a burst of load hits both alike
        for i, args in enumerate((common + ["--commands", str(csv)], common + loop)):
            done = subprocess.run([str(host), *args], capture_output=True, text=True, env={}, timeout=600)
            if done.returncode != 0:
                raise RuntimeError(f"closed_loop_host failed: {done.stdout}{done.stderr}")
            seconds[i] = min(seconds[i], float(done.stdout.split("SECONDS")[1].split()[0]))
    return seconds[0], seconds[1]


def best(f, n):
    return min(f() for _ in range(n))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "closed_loop.txt")
    args = parser.parse_args(argv)
    crane_fmu, controller_fmu = ensure_fmus()
    timed = {}

    def closed_fmpy():
        t0 = time.perf_counter()
        timed["run"] = closed_loop.run_fmpy(crane_fmu, controller_fmu, {}, START, DURATION, STEP)
        return time.perf_counter() - t0

    with tempfile.TemporaryDirectory() as tmp:
        osp = closed_loop.write_osp(Path(tmp) / "OspSystemStructure.xml", crane_fmu, controller_fmu,
                                    {}, START, STEP, DURATION)

        def closed_cosim():
            t0 = time.perf_counter()
            closed_loop.run_libcosim(osp, DURATION, STEP)
            return time.perf_counter() - t0

        loop = best(closed_fmpy, args.repeat)
        r = timed["run"]
        commands = list(zip(*(r[f"controller.{n}"] for n in closed_loop.COMMANDS)))
        measured = list(zip(*(r[n] for n in closed_loop.MEASURED)))
        alone = best(lambda: crane_alone_fmpy(crane_fmu, commands), args.repeat)
        controller = best(lambda: controller_alone_fmpy(controller_fmu, measured), args.repeat)
        cosim = best(closed_cosim, args.repeat)
        cosim_alone = best(lambda: crane_alone_libcosim(crane_fmu, tmp), args.repeat)
        host_alone, host_loop = c_host(crane_fmu, controller_fmu, commands, args.repeat, tmp)
    rows = [("crane alone, fmpy master", alone), ("controller's calls alone, fmpy", controller),
            ("closed loop, fmpy master", loop), ("crane alone, libcosim", cosim_alone),
            ("closed loop, libcosim", cosim), ("crane alone, C host", host_alone),
            ("closed loop, C host", host_loop)]
    steps = DURATION / STEP
    lines = [f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.node()}, {platform.processor() or platform.machine()}, "
             f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}",
             f"{DURATION:g} s simulated at {STEP:g} s ({int(steps)} steps), best of {args.repeat}:"]
    for name, t in rows:
        lines.append(f"  {name:32s} {t:7.3f} s  {DURATION / t:6.0f} x real time  {t / steps * 1e6:6.1f} us/step")
    added = {"libcosim": cosim / cosim_alone - 1, "C host": host_loop / host_alone - 1}
    other = {"fmpy master": loop / alone - 1, "controller's calls / crane's (fmpy)": controller / alone}
    lines.append("controller's added cost: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in added.items())
                 + " (goal <= 5 %); " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in other.items()))
    text = "\n".join(lines)
    print(text)
    record(rows, added, other, args.repeat)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "a") as f:
        f.write(text + "\n\n")
    return 0 if max(added.values()) <= 0.05 else 1


def record(rows, added: dict, other: dict, repeat: int) -> None:
    steps = DURATION / STEP
    rec = Recorder("bench_closed_loop", "The closed-loop baseline move (LQR, girder travel) "
                   "through libcosim, the fmpy master and a C host, against the crane alone")
    rec.table(f"{DURATION:g} s simulated at {STEP * 1000:g}-ms steps, best of {repeat}",
              ["run", "wall (s)", "x real time", "us per step"],
              [[name, round(t, 3), round(DURATION / t), round(t / steps * 1e6, 1)] for name, t in rows])
    rec.table("The controller's added cost (goal: at most 5 % in libcosim and the C host)",
              ["where", "added"],
              [[k, f"{100 * v:.1f} %"] for k, v in {**added, **other}.items()])
    rec.write()


if __name__ == "__main__":
    sys.exit(main())
