"""Benchmark: the closed-loop baseline move (6-m girder travel under LQR, 45 s at 10 ms)
through libcosim and through the fmpy master, against the crane FMU alone in the same
master, in the same process.

    python benchmarks/bench_closed_loop.py [--repeat N]

Runs (best of N each): the crane FMU alone in the fmpy master's calls and bookkeeping, fed
the closed loop's recorded commands (what the crane costs without the controller); the
controller FMU's own calls alone, fed the crane's recorded outputs; the closed loop with the
fmpy master; the crane alone in libcosim (zero input, the same observer); the closed loop
in libcosim from its system structure file. Prints wall times, real-time factors and the
controller's added cost relative to the crane's (goal: at most 20 %). Exit status 1 if the
goal is missed.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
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


def best(f, n):
    return min(f() for _ in range(n))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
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
    rows = [("crane alone, fmpy master", alone), ("controller's calls alone, fmpy", controller),
            ("closed loop, fmpy master", loop), ("crane alone, libcosim", cosim_alone),
            ("closed loop, libcosim", cosim)]
    steps = DURATION / STEP
    print(f"{DURATION:g} s simulated at {STEP:g} s ({int(steps)} steps), best of {args.repeat}:")
    for name, t in rows:
        print(f"  {name:32s} {t:7.3f} s  {DURATION / t:6.0f} x real time  {t / steps * 1e6:6.1f} us/step")
    added = {"fmpy master": loop / alone - 1, "libcosim": cosim / cosim_alone - 1,
             "controller's calls / crane's": controller / alone}
    print("controller's added cost: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in added.items())
          + "; goal <= 20 %")
    return 0 if max(added.values()) <= 0.2 else 1
    return 0 if max(added_fmpy, added_cosim) <= 0.2 else 1


if __name__ == "__main__":
    sys.exit(main())
