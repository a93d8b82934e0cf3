"""Sweep speed and memory: serial in-process against a 2-worker LocalCluster, and the client's
memory over a 1,000-sample sweep.

    python benchmarks/bench_sweep.py [--runs 24] [--repeat 3] [--samples 1000] [--fmu PATH]
                                     [--quiet-wait S] [--no-industrial]

0. The industrial crane (scenarios/industrial.toml), each payload, 60 s: the direct solve
   (``crane.simulate``) and the FMU through fmpy (``runner.simulate_run``), x real time by
   the wall clock and per CPU second of this process (on a shared machine the second is the
   steadier number).
1. ``--runs`` runs of the baseline crane (case 1's middle variant, 60 s), the initial swing
   varied a little so that every run costs the same: serially in this process
   (``workers=0``), then ``--repeat`` times on the sweep's own 2-worker LocalCluster
   (``crane_scenarios.local_cluster``, started and warmed up once beforehand, both workers
   having run: start-up timed separately) and serially again, each cluster run compared with
   the mean of the serial runs before and after it; all write their rows to an output folder
   as the command does. Every repetition is printed, with the CPU time other processes took on
   the machine meanwhile (from the system's CPU counters minus this process tree's: a
   benchmark on a shared machine means something only where that is near zero) and the
   load average (``--quiet-wait S``: each repetition first waits up to S s for a quiet
   machine). Speed-up = serial / cluster wall time. Scheduling overhead per run =
   (cluster wall time x workers - sum of the runs' own wall times) / runs, against the mean
   run time: everything that is not a run (loading the sweep file, connecting, scattering
   the FMU, the gaps between runs on a worker, the end where one worker has finished and the
   other not, merging the table; the serial sweep's own time outside its runs is printed
   with it). Dask's task stream splits it into the gaps between runs, the start (sweep
   called -> first run started), the end (last run finished -> sweep returned) and the time
   one worker waits at the end for the other's last run. After each repetition, a control
   without Dask: 12 of these runs in one plain process, in two plain processes at once, and
   in one again: how much slower a run gets when both cores run one, the machine's own
   ceiling for any 2-worker speed-up.
2. ``--samples`` Latin hypercube samples of 10-s runs (payload, rope stiffness, rope length)
   by the command ``crane-scenarios sweep`` in a process of its own, written to Parquet as
   they finish: with ``--scheduler`` (the client alone, against the cluster above) and with
   ``--workers 2`` (its own LocalCluster, whose scheduler and nannies share the client's
   process). The client's peak resident memory over its whole life (the kernel's VmHWM,
   read every 0.1 s until it exits) in MiB (2^20 bytes) and MB (10^6 bytes), and its
   resident memory when the first rows and half of them had been written and at the last
   reading before it exited; its short-lived children (the Latin hypercube sampler, the
   figure drawer) separately.
"""
from __future__ import annotations

from record import Recorder  # first: it notes the load before the benchmark
import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import psutil

ROOT = Path(__file__).resolve().parent.parent
CASE1 = (ROOT / "scenarios" / "case1.toml").as_posix()
MiB, MB = 2**20, 1e6
REC = Recorder("bench_sweep", "Sweeps on Dask: speed-up, overhead, the client's memory")


class OthersCPU:
    """CPU seconds used on the machine by processes outside this process tree while the
    block runs (all CPUs' busy time minus this process's and its children's)."""

    @staticmethod
    def _mine() -> float:
        total = 0.0
        me = psutil.Process()
        for p in (me, *me.children(recursive=True)):
            try:
                c = p.cpu_times()
                total += c.user + c.system + c.children_user + c.children_system
            except psutil.Error:   # ended meanwhile: its time is lost from both sides
                pass
        return total

    @staticmethod
    def _busy() -> float:
        c = psutil.cpu_times()
        return sum(c) - c.idle - getattr(c, "iowait", 0.0)

    def __enter__(self):
        self.t, self.busy, self.mine = time.monotonic(), self._busy(), self._mine()
        return self

    def __exit__(self, *exc):
        self.wall = time.monotonic() - self.t
        self.cpu = max(0.0, (self._busy() - self.busy) - (self._mine() - self.mine))

    def __str__(self):
        return (f"others' CPU {self.cpu:.2f} s in {self.wall:.1f} s "
                f"({100 * self.cpu / (self.wall * psutil.cpu_count()):.0f} % of the machine), "
                f"load {psutil.getloadavg()[0]:.2f}")


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def baseline_grid(folder: Path, runs: int) -> Path:
    values = [0.05 + 1e-4 * k for k in range(runs)]
    return _write(folder, f"baseline{runs}", f"""
[sweep]
scenario = "{CASE1}"
variant = "EA_2.8e3"
[[quantity]]
parameters = ["init.thetaX1"]
values = {values}
""")


def samples(folder: Path, n: int) -> Path:
    return _write(folder, "samples", f"""
[sweep]
scenario = "{CASE1}"
variant = "EA_2.8e3"
duration = 10.0
design = "samples"
samples = {n}
seed = 1
[[quantity]]
name = "payload"
parameters = {{ "cargo.m" = 1.0, "cargo.J" = 0.75 }}
uniform = [0.5, 2.0]
[[quantity]]
name = "EA"
parameters = ["rope1.EA", "rope2.EA"]
loguniform = [2.8e2, 2.8e4]
[[quantity]]
name = "rope_length"
parameters = ["rope1.l", "rope2.l"]
uniform = [2.5, 5.0]
""")


def _kib(pid: int, field: str) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return float(line.split()[1]) * 1024
    return 0.0


def client_memory(cmd, out: Path, every=0.1):
    """Run the client command; read its resident memory (VmRSS), its peak (VmHWM) and the
    rows written so far (part files) every ``every`` s until it exits; the peak of its own
    children that draw the samples and the figures. Returns ([(s, rss, rows)], peak, children's peak,
    exit code), memory in bytes."""
    import pyarrow.parquet as pq

    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ps, trace, t0 = psutil.Process(proc.pid), [], time.monotonic()
    seen, rows, peak, kids = set(), 0, 0.0, {}
    while proc.poll() is None:
        try:
            rss, peak = _kib(proc.pid, "VmRSS"), max(peak, _kib(proc.pid, "VmHWM"))
            for c in ps.children():
                if any("crane_scenarios.sweeps." in a for a in c.cmdline()):   # sampler, figures
                    kids[c.pid] = max(kids.get(c.pid, 0.0), _kib(c.pid, "VmHWM"))
        except (OSError, psutil.Error):   # it exited meanwhile
            break
        parts = out / "parts"
        for f in sorted(parts.glob("part-*.parquet")) if parts.is_dir() else []:
            if f.name not in seen:
                try:
                    rows += pq.read_metadata(f).num_rows
                    seen.add(f.name)
                except OSError:   # merged and removed at the end
                    pass
        trace.append((time.monotonic() - t0, rss, rows))
        time.sleep(every)
    err = proc.stderr.read().decode()
    rc = proc.wait()
    if rc != 0:
        print(err)
    return trace, peak, max(kids.values(), default=0.0), rc


def industrial(fmu) -> None:
    from crane import Parameters, simulate
    from crane_scenarios.paper import runner
    from crane_scenarios.common.drives import accelerations
    from crane_scenarios.common.scenario import load

    s = load(ROOT / "scenarios" / "industrial.toml")
    print(f"industrial crane, {s.duration:g} s per run (best of 3)")
    rows = []
    for run in s.variants:
        p = Parameters.from_fmi(run.start_values)
        direct, through_fmu = [], []
        for _ in range(3):
            t, c = time.perf_counter(), time.process_time()
            simulate(p, s.duration, s.step, accelerations(s.drive, s.step))
            direct.append((time.perf_counter() - t, time.process_time() - c))
            t, c = time.perf_counter(), time.process_time()
            runner.simulate_run(fmu, run.start_values, s.drive, s.duration, s.step)
            through_fmu.append((time.perf_counter() - t, time.process_time() - c))
        (dw, dc), (fw, fc) = min(direct), min(through_fmu)
        print(f"  {run.label:>5}: direct solve {dw:.2f} s wall = {s.duration / dw:.0f}x real time "
              f"({s.duration / dc:.0f}x per CPU second); FMU (fmpy simulate_fmu) {fw:.2f} s = "
              f"{s.duration / fw:.0f}x ({s.duration / fc:.0f}x per CPU second)")
        rows.append([run.label, round(s.duration / dw), round(s.duration / dc),
                     round(s.duration / fw), round(s.duration / fc)])
    REC.table(f"The industrial crane, {s.duration:g} s per run, best of 3 (x real time)",
              ["payload", "direct solve", "direct, per CPU second", "FMU (simulate_fmu)",
               "FMU, per CPU second"], rows)


def wait_until_quiet(limit: float) -> str:
    """Wait (at most ``limit`` s) until other processes have used under 5 % of the machine
    for 3 s; say how it went."""
    t0 = time.monotonic()
    while True:
        with OthersCPU() as q:
            time.sleep(3.0)
        if q.cpu < 0.05 * q.wall * psutil.cpu_count():
            return f"quiet after {time.monotonic() - t0:.0f} s"
        if time.monotonic() - t0 > limit:
            return f"not quiet after {limit:.0f} s, measured anyway"


def _task_stream_split(records, t_enter: float, t_return: float):
    """From Dask's task stream of one sweep: the mean gap (s) between consecutive runs on a
    worker, the start (sweep called -> first run started), the end (last run finished ->
    sweep returned) and how long one worker was idle at the end while another finished."""
    by_worker = {}
    for r in records:
        for s in r["startstops"]:
            if s["action"] == "compute" and r["key"].startswith("crane-run"):
                by_worker.setdefault(r["worker"], []).append((s["start"], s["stop"]))
    gaps = [b[0] - a[1] for v in by_worker.values() for a, b in zip(sorted(v), sorted(v)[1:])]
    first = min(a for v in by_worker.values() for a, _ in v)
    ends = [max(b for _, b in v) for v in by_worker.values()]
    return sum(gaps) / max(len(gaps), 1), first - t_enter, t_return - max(ends), \
        max(ends) - min(ends)


# one plain process running runs serially; prints its mean time per run after the first
# (which unpacks and instantiates the FMU)
PLAIN = ("import sys, crane_scenarios; "
         "df = crane_scenarios.sweep(sys.argv[1], workers=0, fmu=sys.argv[2]); "
         "print(df['wall_time'].iloc[1:].mean())")


def plain_processes(grid: Path, fmu, n: int) -> list[float]:
    """Mean time per run (s) of each of ``n`` plain processes (no Dask) started together,
    each running the sweep serially."""
    procs = [subprocess.Popen([sys.executable, "-c", PLAIN, str(grid), str(fmu)],
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
             for _ in range(n)]
    return [float(p.communicate()[0]) for p in procs]


def machine_ceiling(fmu, tmp: Path) -> float:
    """The machine's own limit on two workers: 12 runs in one plain process, in two at once
    and in one again; returns 2 / (slow-down of a run when two run at once)."""
    grid = baseline_grid(tmp, 12)
    alone = plain_processes(grid, fmu, 1)
    with OthersCPU() as quiet:
        both = plain_processes(grid, fmu, 2)
    alone += plain_processes(grid, fmu, 1)
    slower = sum(both) / len(both) / (sum(alone) / len(alone))
    print(f"  control, no Dask: a run in one plain process alone {alone[0]:.3f} s, "
          f"{alone[1]:.3f} s; in two at once {both[0]:.3f} s, {both[1]:.3f} s: "
          f"{100 * (slower - 1):+.1f} %, so two workers could be at most {2 / slower:.2f}x "
          f"faster [{quiet}]")
    return 2 / slower


def speed(fmu, runs: int, repeat: int, tmp: Path, quiet_wait: float = 0.0):
    """Part 1; returns the running cluster (for part 2)."""
    from dask.distributed import Client, get_task_stream

    from crane_scenarios import local_cluster, sweep
    from crane_scenarios.sweeps.metrics import METRICS

    grid = baseline_grid(tmp, runs)
    sweep(grid, workers=0, fmu=fmu)   # warm-up: imports, FMU unpacked in this process
    t = time.perf_counter()
    cluster = local_cluster(2)
    observer = Client(cluster)   # this process's view of the scheduler's task stream
    # warm-up as for the serial run: the workers import the package and fmpy at their first run
    warm = baseline_grid(tmp, 4)
    while sweep(warm, scheduler=cluster.scheduler_address, fmu=fmu)["worker"].nunique() < 2:
        pass
    t_start = time.perf_counter() - t
    print(f"{runs} baseline runs of 60 s, {repeat} repetitions; the sweep's 2-worker LocalCluster "
          f"started and warmed up in {t_start:.2f} s")
    def serial(k):
        out = tmp / f"serial-{k}"
        with OthersCPU() as quiet:
            t = time.perf_counter()
            df = sweep(grid, workers=0, fmu=fmu, out=out, figures=False)
            wall = time.perf_counter() - t
        shutil.rmtree(out)
        print(f"  serial    {wall:5.2f} s ({df['wall_time'].mean():.3f} s per run, "
              f"{df['cpu_time'].mean():.3f} s CPU; {1e3 * (wall - df['wall_time'].sum()):.0f} ms "
              f"not in a run) [{quiet}]")
        return wall, df

    # serial, cluster, serial, cluster, ..., serial: each cluster run against the mean of the
    # serial runs before and after it, so that a drift of the machine's speed (seen here: the
    # same serial run 0.35-0.44 s of CPU per run within minutes, the machine otherwise idle)
    # cancels to first order
    if quiet_wait:
        print(f"  {wait_until_quiet(quiet_wait)}")
    before, first = serial(0)
    ratios, overheads, ceilings, rows = [], [], [], []
    for k in range(1, repeat + 1):
        if quiet_wait:
            print(f"  {wait_until_quiet(quiet_wait)}")
        out_par = tmp / f"cluster-{k}"
        with OthersCPU() as quiet, get_task_stream(observer) as stream:
            t_enter = time.time()
            t = time.perf_counter()
            par = sweep(grid, scheduler=cluster.scheduler_address, fmu=fmu, out=out_par,
                        figures=False)
            t_par = time.perf_counter() - t
            t_return = time.time()
        shutil.rmtree(out_par)
        gap, head, tail, idle = _task_stream_split(stream.data, t_enter, t_return)
        mean_run = par["wall_time"].mean()
        overhead = (t_par * 2 - par["wall_time"].sum()) / len(par)
        print(f"  #{k} cluster {t_par:5.2f} s ({mean_run:.3f} s per run on a worker, "
              f"{par['cpu_time'].mean():.3f} s CPU) [{quiet}]")
        after, df = serial(k)
        t_serial = (before + after) / 2
        ratios.append(t_serial / t_par)
        overheads.append(overhead / mean_run)
        same = first[list(METRICS)].equals(par[list(METRICS)])
        print(f"     speed-up {t_serial / t_par:.2f}x against the mean serial time {t_serial:.2f} s "
              f"({t_serial / (t_par + t_start):.2f}x with the start-up); overhead "
              f"{overhead * 1e3:.1f} ms per run = {100 * overhead / mean_run:.1f} % of a run "
              f"(gaps between runs {gap * 1e3:.1f} ms, start {head * 1e3:.0f} ms, end "
              f"{tail * 1e3:.0f} ms, a worker idle at the end {idle * 1e3:.0f} ms); metrics "
              f"identical: {same}")
        before = after
        ceilings.append(machine_ceiling(fmu, tmp))
        rows.append([k, round(t_par, 2), round(t_serial, 2), round(t_serial / t_par, 2),
                     round(ceilings[-1], 2), round(100 * overhead / mean_run, 1),
                     round(gap * 1e3, 1), str(same), str(quiet)])
    print(f"  every repetition: speed-up {', '.join(f'{r:.2f}' for r in ratios)}x; overhead "
          f"{', '.join(f'{100 * o:.1f}' for o in overheads)} % of a run; the machine's ceiling "
          f"{', '.join(f'{c:.2f}' for c in ceilings)}x")
    REC.table(f"{runs} baseline runs of 60 s: the sweep's 2-worker LocalCluster against the same runs "
              "serially in process (the mean of the serial sweeps before and after)",
              ["repetition", "cluster (s)", "serial (s)", "speed-up", "the machine's ceiling",
               "overhead (% of a run)", "gap between runs (ms)", "metrics identical",
               "other processes meanwhile"], rows,
              "The ceiling: the same runs in two plain processes at once against one alone, "
              "measured after each repetition.")
    observer.close()
    return cluster


def memory(fmu, n: int, tmp: Path, cluster) -> None:
    """Part 2."""
    path = samples(tmp, n)
    rows = []
    for where in (["--scheduler", cluster.scheduler_address], ["--workers", "2"]):
        out = tmp / f"samples-out-{where[0][2:]}"
        cmd = [sys.executable, "-m", "crane_scenarios", "sweep", str(path), *where,
               "--fmu", str(fmu), "--out", str(out), "-q"]
        with OthersCPU() as quiet:
            t = time.perf_counter()
            trace, peak, kids, rc = client_memory(cmd, out)
            t_s = time.perf_counter() - t
        df = pd.read_parquet(out / "results.parquet")
        at = {}
        for label, cond in (("the first rows", lambda r: r > 0), ("half", lambda r: r >= n // 2)):
            at[label] = next((m for _, m, r in trace if cond(r)), float("nan"))
        at["its last reading"] = trace[-1][1]
        print(f"{n} Latin hypercube samples of 10 s, `crane-scenarios sweep {where[0]}` (exit {rc}): "
              f"{t_s:.1f} s, {int((df['status'] == 'ok').sum())} ok, "
              f"{int((df['status'] != 'ok').sum())} failed [{quiet}]")
        print(f"  client peak RSS over its whole run {peak / MiB:.1f} MiB = {peak / MB:.1f} MB; RSS "
              + ", ".join(f"{v / MiB:.1f} MiB at {k}" for k, v in at.items())
              + f"; its sampler/figure child processes peaked at {kids / MiB:.1f} MiB")
        rows.append([where[0], round(t_s, 1), int((df["status"] == "ok").sum()),
                     round(peak / MiB, 1), round(at["half"] / MiB, 1), str(quiet)])
        shutil.rmtree(out)
    REC.table(f"{n} Latin hypercube samples of 10 s through `crane-scenarios sweep`: the client",
              ["cluster", "wall (s)", "runs ok", "peak RSS (MiB)", "RSS at half (MiB)",
               "other processes meanwhile"], rows)


def main(argv=None) -> int:
    from crane_scenarios.common.fmus import ensure_fmu

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--fmu", type=Path, default=None)
    ap.add_argument("--no-industrial", action="store_true", help="skip part 0")
    ap.add_argument("--quiet-wait", type=float, default=0.0, metavar="S",
                    help="before each repetition of part 1, wait up to S s for the machine to be "
                         "quiet (others under 5 %% for 3 s); every repetition is reported")
    args = ap.parse_args(argv)
    fmu = ensure_fmu(args.fmu)
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    print(f"load average {' '.join(f'{x:.2f}' for x in psutil.getloadavg())} on "
          f"{psutil.cpu_count()} cores")
    if not args.no_industrial:
        industrial(fmu)
    cluster = speed(fmu, args.runs, args.repeat, tmp, args.quiet_wait)
    try:
        if args.samples:
            memory(fmu, args.samples, tmp, cluster)
    finally:
        cluster.close()
        shutil.rmtree(tmp, ignore_errors=True)
    REC.write()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
