"""Benchmark: the standalone FMU in a C host against the direct solve from Python, in one run.

    python benchmarks/bench_standalone.py [--out DIR] [--repeat N]

The paper's 60-s baseline (the FMUs' start values, the girder-travel trapezoid 0 -> 0.133 m/s
over 0-15 s, cruise, back to 0 at 60 s, as accelerations held over each 10-ms step):

- C host, standalone: tests/c_host/standalone_host2.c (compiled here with gcc) driving
  dist/standalone/ElasticDualTrolleyCrane.fmu: per step fmi2SetReal (3 inputs), fmi2DoStep,
  fmi2GetReal (every output); its own clock around the step loop (no start-up, no printing);
- direct:  crane.simulate in this process (CraneModel stepped every 10 ms, a ctypes call per
  step, outputs recorded).

(The pythonfmu FMU runs pythonfmu's own binary, which a host without Python cannot load: it
is not in this comparison; benchmarks/bench_fmu.py measures it in fmpy.)

Best of N each. Prints the times, the ratio and the real-time factors, and the largest
difference between the runs' results. Exit status 1 if the standalone FMU is slower than the
direct solve, or if the results differ by more than 1e-12.
"""
from __future__ import annotations

from record import Recorder  # first: it notes the load before the benchmark
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
for p in (ROOT / "tests",):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from crane_build import cli as build_fmu  # noqa: E402  (DEFAULT_OUT, FMU_FILENAME, build, is_stale)
from fmpy import extract, read_model_description  # noqa: E402
from crane_build.standalone import FMI2_FILENAME  # noqa: E402
from support.standalone import (DT, GIRDER_TRAVEL, compile_linux_host, direct_solve,  # noqa: E402
                                host_arguments, max_error, parse_host, step_inputs, write_inputs)

T_END = 60.0


def host_run(host: Path, fmu: Path, work: Path, inputs: Path, repeat: int):
    """(best step-loop seconds, results) of the C host driving fmu."""
    md = read_model_description(str(fmu))
    folder = extract(str(fmu), str(work / fmu.stem))
    best, result = float("inf"), None
    for _ in range(repeat):
        done = subprocess.run([str(host), *host_arguments(md, folder, str(inputs), stop=T_END)],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            sys.exit(f"{host.name} {fmu.name} failed:\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
        result, flags = parse_host(done.stdout)
        best = min(best, float(flags["STEP_SECONDS"][0]))
    return best, result


def direct_run(repeat: int):
    best, result = float("inf"), None
    for _ in range(repeat):
        started = time.perf_counter()
        result = direct_solve({}, GIRDER_TRAVEL, T_END)
        best = min(best, time.perf_counter() - started)
    return best, result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=build_fmu.DEFAULT_OUT,
                        help="folder of the built FMUs (built there if missing or stale)")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    standalone = args.out / FMI2_FILENAME
    if build_fmu.is_stale(args.out / build_fmu.FMU_FILENAME) or not standalone.is_file():
        build_fmu.build(args.out)
    with tempfile.TemporaryDirectory(prefix="bench_standalone_") as tmp:
        work = Path(tmp)
        host = compile_linux_host(2, work / "standalone_host2")
        inputs = write_inputs(work / "inputs.csv", step_inputs(GIRDER_TRAVEL, round(T_END / DT)))
        t_standalone, r_standalone = host_run(host, standalone, work, inputs, args.repeat)
        t_direct, r_direct = direct_run(args.repeat)
    rows = [("C host, standalone FMU", t_standalone), ("direct solve (Python)", t_direct)]
    print(f"60-s baseline, 10-ms steps, best of {args.repeat}:")
    for label, t in rows:
        print(f"  {label:24s} {t:7.3f} s  {T_END / t:7.0f} x real time")
    print(f"  direct / standalone:    {t_direct / t_standalone:.2f}")
    err_direct, name_direct = max_error(r_standalone, r_direct)
    print(f"  largest difference: vs direct {err_direct:.1e} ({name_direct})")
    ok = t_standalone <= t_direct and err_direct <= 1e-12
    rec = Recorder("bench_standalone", "The standalone FMU (FMI 2.0) in a C host")
    rec.table(f"60-s baseline, 10-ms steps, best of {args.repeat}; the C host's own clock around "
              "its step loop", ["run", "wall (s)", "x real time", "x the standalone FMU's time"],
              [[label, round(t, 3), round(T_END / t), round(t / t_standalone, 2)] for label, t in rows],
              f"Largest difference of the standalone FMU's outputs against the direct solve: "
              f"{err_direct:.1e} ({name_direct}).")
    rec.write()
    if not ok:
        print("FAILED: the standalone FMU must be at least as fast as the direct solve and "
              "agree with it to 1e-12")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
