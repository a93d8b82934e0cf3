"""Instructions, not seconds: the C core's work on a run, counted by valgrind's callgrind,
which no other load on the machine changes. Prints numbers; asserts nothing.

    python benchmarks/bench_instructions.py [--compare REV] [--seconds S]

Steps the core directly (benchmarks/core_steps.c, no FMI layer) at 10-ms communication steps
over S simulated seconds (default 10): the paper's baseline under its girder travel, and the
industrial crane of bench_stiff.py (undamped, the automatic choice of method) at several N, M.
With --compare, the same runs of the core of another commit (its fmu_src/core, by git
archive; the variable tables and the header generated from them are this tree's) and the
ratio old / new: how many times less work this tree does. Needs valgrind (not a dependency
of the package: apt's valgrind). Writes benchmarks/results/bench_instructions.json.
"""
from record import Recorder  # first: it notes the load before the benchmark
import argparse
import io
import re
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

from bench_stiff import INDUSTRIAL
from crane import native_build, toolchain
from crane import native_config as config

ROOT = Path(__file__).resolve().parent.parent
RUNS = {"paper baseline (3,1)": ["held"]}


def industrial(N: int, M: int) -> list[str]:
    """core_steps' arguments for bench_stiff's industrial crane at N, M"""
    crane = INDUSTRIAL.replace(n_girder=N, n_rope=M).to_fmi()
    return ["industrial", *(f"{name}={float(value)!r}" for name, value in crane.items())]


RUNS.update({f"industrial ({N},{M})": industrial(N, M)
             for N, M in ((1, 2), (3, 1), (3, 3), (4, 3), (5, 3), (7, 1), (7, 3))})


def build(core_dir: Path, work: Path) -> Path:
    """core_steps built from the core sources in core_dir"""
    config.write(work)
    sources = [core_dir / Path(s).name for s in native_build.CORE_SOURCES]
    return toolchain.compile_executable(native_build.host_target(),
                                        [ROOT / "benchmarks" / "core_steps.c", *sources],
                                        [work, core_dir], work / "core_steps",
                                        native_build.CFLAGS_PORTABLE)


def old_core(rev: str, work: Path) -> Path:
    tar = subprocess.run(["git", "archive", rev, "fmu_src/core"], cwd=ROOT, check=True,
                         capture_output=True).stdout
    tarfile.open(fileobj=io.BytesIO(tar)).extractall(work)
    return work / "fmu_src" / "core"


def instructions(exe: Path, seconds: float, args: list[str], work: Path) -> tuple[int, int]:
    """(instructions, evaluations) of one run"""
    out = work / "callgrind.out"
    done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                           str(exe), "0.01", repr(seconds), *args],
                          capture_output=True, text=True, check=True)
    nfev = int(float(re.search(r"nfev=(\S+)", done.stdout).group(1)))
    total = re.search(r"summary:\s*(\d+)", out.read_text()).group(1)
    return int(total), nfev


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--compare", metavar="REV", help="a commit whose core to count too")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args()
    if not shutil.which("valgrind"):
        raise SystemExit("bench_instructions needs valgrind (apt-get install valgrind)")
    rec = Recorder("bench_instructions", "Instructions of the C core per run (callgrind)")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "new").mkdir()
        exes = {"this tree": build(ROOT / "fmu_src" / "core", tmp / "new")}
        if args.compare:
            (tmp / "old").mkdir()
            exes[args.compare] = build(old_core(args.compare, tmp / "old"), tmp / "old")
        columns = ["run", "instructions (M)", "evaluations", "per evaluation (k)"]
        if args.compare:
            columns += [f"{args.compare}: instructions (M)", "evaluations", "old / new"]
        print("  ".join(columns))
        rows = []
        for name, run in RUNS.items():
            counts = {label: instructions(exe, args.seconds, run, tmp) for label, exe in exes.items()}
            ir, nfev = counts["this tree"]
            row = [name, round(ir / 1e6, 1), nfev, round(ir / nfev / 1e3, 1)]
            if args.compare:
                ir_old, nfev_old = counts[args.compare]
                row += [round(ir_old / 1e6, 1), nfev_old, round(ir_old / ir, 2)]
            rows.append(row)
            print("  ".join(str(c) for c in row), flush=True)
    rec.table(f"{args.seconds:g} s simulated at 10-ms steps, the core stepped directly",
              columns, rows, "instructions: callgrind's total for the process (preparation "
              "included); per evaluation: that total over the evaluations, the integrator's "
              "own work included")
    rec.write()


if __name__ == "__main__":
    main()
