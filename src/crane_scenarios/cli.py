"""crane-scenarios: run the paper's scenarios through the FMU and write figures and a report.

    crane-scenarios run scenarios/case1.toml [more files ...] [--out DIR]
    crane-scenarios run --all [--out DIR]
    crane-scenarios check FILE ...        (validate scenario files, run nothing)
    crane-scenarios list                  (the shipped scenarios)
    crane-scenarios sweep FILE [--workers N | --scheduler ADDRESS] [--out DIR] [--series] [--restart]
    crane-scenarios closed-loop [FILE ...] [--out DIR]   (anti-sway control, scenarios/closed_loop)
    crane-scenarios animate RUN [RUN ...] [--out FILE.gif|.mp4] [--fps F] [--duration S]
                            [--start S] [--end S] [--scale K] [--results DIR]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common.scenario import ScenarioError, load, load_all

# the shipped scenarios: the clone's scenarios/ folder, when run from the clone's root
SCENARIO_DIR = Path("scenarios")


def shipped_scenarios() -> list[Path]:
    """The scenario files shipped with the project (scenarios/*.toml), cases in order."""
    files = sorted(SCENARIO_DIR.glob("*.toml"))
    if not files:
        raise ScenarioError(f"no scenario files found in {SCENARIO_DIR.resolve()}: run from the "
                            "root of a clone of the project, or give the scenario files")
    return files


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="crane-scenarios",
        description="Run the elastic dual-trolley crane's scenarios (the paper's six cases and "
                    "its validation) through the FMU with fmpy; write CSV time series, figures "
                    "and a report.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run scenario files and write the output folder")
    r.add_argument("files", nargs="*", type=Path, help="scenario TOML files")
    r.add_argument("--all", action="store_true",
                   help=f"run every shipped scenario ({SCENARIO_DIR})")
    r.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                   help="output folder, replaced as a whole when the run is complete "
                        "(default: results)")
    r.add_argument("--fmu", type=Path, default=None, metavar="FMU",
                   help="use this FMU as it is (default: the project's FMU, rebuilt if it is "
                        "missing or stale)")
    r.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                   help="worker processes (default: one per CPU core)")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    c = sub.add_parser("check", help="validate scenario files without running them")
    c.add_argument("files", nargs="*", type=Path)
    c.add_argument("--all", action="store_true", help="check every shipped scenario")
    sub.add_parser("list", help="list the shipped scenarios")
    w = sub.add_parser("sweep", help="run a parameter sweep (sweeps/*.toml) on Dask")
    w.add_argument("file", type=Path, help="sweep TOML file")
    where = w.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="start a local Dask cluster of N worker processes (default: one per "
                            "CPU core; 0: run serially in this process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="use a running Dask cluster, e.g. tcp://HOST:8786")
    w.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: sweep-results/<sweep name>); re-running into "
                        "it computes only the missing or failed runs")
    w.add_argument("--fmu", type=Path, default=None, metavar="FMU",
                   help="use this FMU (default: the project's, rebuilt if missing or stale)")
    w.add_argument("--series", action="store_true",
                   help="also write each run's time series (series/run-NNNNNN.parquet)")
    w.add_argument("--restart", action="store_true",
                   help="discard earlier results in the output folder instead of resuming")
    w.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    k = sub.add_parser("closed-loop", help="run closed-loop (anti-sway control) scenarios")
    k.add_argument("files", nargs="*", type=Path,
                   help="closed-loop scenario files (default: every scenarios/closed_loop/*.toml)")
    k.add_argument("--out", type=Path, default=Path("results-closed-loop"), metavar="DIR",
                   help="output folder (default: results-closed-loop)")
    k.add_argument("--jobs", "-j", type=int, default=None, metavar="N", help="worker processes")
    a = sub.add_parser("animate", help="render a run as an animation (GIF; MP4 with ffmpeg)")
    a.add_argument("runs", nargs="+",
                   help="a run's CSV file, or its name in the results folder (e.g. "
                        "case1/EA_2.8e4); several are drawn side by side")
    a.add_argument("--results", type=Path, default=Path("results"), metavar="DIR",
                   help="the folder run names are looked up in (default: results)")
    a.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="the animation, .gif or .mp4 (default: the first run's CSV with .gif)")
    a.add_argument("--fps", type=float, default=None, metavar="F",
                   help="frames per second (default: 5)")
    a.add_argument("--duration", type=float, default=None, metavar="S",
                   help="the animation's length in s (default: the time window's: real time)")
    a.add_argument("--start", type=float, default=0.0, metavar="S",
                   help="simulated time where the animation starts (s, default: 0)")
    a.add_argument("--end", type=float, default=None, metavar="S",
                   help="simulated time where it ends (s, default: the run's end)")
    a.add_argument("--scale", type=float, default=None, metavar="K",
                   help="draw the girder's deflection K times enlarged (default: a round "
                        "factor that makes it visible; the picture says which)")
    a.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    return p


def run_geometry(csv: Path):
    """The span and lug distance of a run's CSV, from the scenario file it was run from (a
    paper scenario through its output folder's manifest, or a shipped closed-loop scenario);
    the baseline crane's if neither knows the run."""
    from .closed_loop import scenarios as closed_loop
    from .common.animate import Geometry
    from .paper import runner

    return Geometry.of(runner.run_parameters(csv) or closed_loop.run_parameters(csv) or {})


def _animate(args) -> int:
    from .common.animate import FPS, AnimationError, animate, resolve

    try:
        csvs = [resolve(r, args.results) for r in args.runs]
        out = args.out or csvs[0].with_suffix(".gif")
        animate(csvs, out, fps=args.fps or FPS, duration=args.duration, start=args.start,
                end=args.end, scale=args.scale, geometry=[run_geometry(c) for c in csvs],
                progress=not args.quiet)
    except AnimationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    return 0


def _closed_loop(args) -> int:
    from .closed_loop import scenarios as cls

    out = cls.run(args.files or cls.shipped(), out=args.out, workers=args.jobs,
                  progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(f"wrote {out}/closed_loop.md")
    return 0


def _sweep(args, parser) -> int:
    from .sweeps.api import SweepError, sweep_table
    from .sweeps.file import load_sweep

    if args.workers is not None and args.workers < 0:
        parser.error("--workers must be at least 0")
    sw = load_sweep(args.file)
    out = args.out or Path("sweep-results") / sw.name
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    try:
        # the table stays pyarrow's: pandas would cost the client ~40 MiB (docs/sweeps.md)
        table = sweep_table(sw, out=out, workers=args.workers, scheduler=args.scheduler,
                            fmu=args.fmu, series=args.series, restart=args.restart,
                            progress=say, bar=not args.quiet)
    except SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    failed = sum(s != "ok" for s in table["status"].to_pylist())
    print(f"wrote {out}/results.parquet ({len(table)} runs, {failed} failed) and {out}/figures")
    return 0


def _files(args, parser) -> list[Path]:
    if args.all and args.files:
        parser.error("give scenario files or --all, not both")
    if args.all:
        return shipped_scenarios()
    if not args.files:
        parser.error("give one or more scenario files, or --all")
    return args.files


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "list":
            for f in shipped_scenarios():
                s = load(f)
                print(f"{f}: {s.title} ({len(s.runs)} runs)")
            return 0
        if args.command == "sweep":
            return _sweep(args, parser)
        if args.command == "closed-loop":
            return _closed_loop(args)
        if args.command == "animate":
            return _animate(args)
        files = _files(args, parser)
        scenarios = load_all(files)
        if args.command == "check":
            for s in scenarios:
                print(f"{s.path}: ok — {s.title}, {len(s.variants)} variants"
                      + (f" + {s.reference.label}" if s.reference else ""))
            return 0
        from .common.fmus import FmuNotFound
        from .common.output import OutputError
        from .paper.runner import RunnerError, run

        progress = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
        if args.jobs is not None and args.jobs < 1:
            parser.error("--jobs must be at least 1")
        try:
            outcome = run(scenarios, out=args.out, fmu=args.fmu, workers=args.jobs,
                          progress=progress)
        except (RunnerError, FmuNotFound, OutputError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 1
        held = sum(1 for _, r in outcome.findings if r.holds)
        failed = [f.id for f, r in outcome.findings if r.holds is False]
        print(f"wrote {outcome.out}/report.md ({held} findings hold"
              + (f", not reproduced: {', '.join(failed)}" if failed else "")
              + f") in {outcome.seconds:.1f} s")
        return 0
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; " + ("the finished runs are kept: re-run the same command to resume"
                                 if args.command == "sweep" else "no output folder was written"),
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
