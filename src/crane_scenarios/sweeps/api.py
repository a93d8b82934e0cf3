"""Parameter sweeps of the FMU on Dask's distributed scheduler.

:func:`sweep` runs every run of a sweep file (``sweep_file.py``) through the FMU and returns
one row per run as a pandas DataFrame: the swept quantities, the summary metrics
(``sweep_metrics.py``), status (``ok``/``failed``), error text, wall and CPU time, the
executing worker and the FMU's GUID. Execution:

- ``workers=N`` starts a ``LocalCluster`` of N worker processes (one thread each; default one
  per core); ``scheduler=ADDRESS`` uses a running cluster; ``workers=0`` runs in this process,
  one run after the other (no Dask).
- The FMU is read once here and scattered to every worker inside the :class:`Job`; each
  worker instantiates it once and resets it between runs (``sweep_run.py``).
- The runs go to Dask in a window (:func:`_window`), refilled as they finish, so that the
  client holds a bounded number of futures however many runs the sweep has.

With an output folder the rows go to Parquet as runs finish (small part files, merged into
``results.parquet`` at the end), so the client's memory stays flat and an interrupted sweep
loses at most the last second of rows. Re-running the same sweep into the same folder
computes only the runs missing or failed there; a changed sweep (its runs, not its comments)
or another FMU is refused unless ``restart=True``.

The client imports only what it needs while the sweep runs (dask.distributed, pyarrow, fmpy
for the FMU's GUID): the table is pyarrow's until :func:`sweep` hands it over as a pandas
DataFrame (:func:`sweep_table` and the command keep it in pyarrow), and the figures are
drawn in a child process (docs/sweeps.md: the client's memory).
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import pickle
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from crane.outputs import INPUT_NAMES

from ..common.drives import input_signal
from .file import Sweep, load_sweep
from .metrics import METRICS
from .run import Job, run_one

RESULTS = "results.parquet"
MANIFEST = "sweep.json"
PARTS = "parts"
SERIES = "series"
FIGURES = "figures"
FLUSH_SECONDS = 1.0
FLUSH_ROWS = 200
PROGRESS_INTERVAL = 0.5   # s, the progress bar's refresh on a terminal
WINDOW_MIN, WINDOW_PER_THREAD = 64, 4   # runs submitted at a time (see _window)
# The sweep's LocalCluster (docs/sweeps.md, speed): on a machine whose every core
# runs a worker, whatever else wakes up takes its time from a run. Dask's statistical profiler
# samples every worker's stack every 10 ms (measured: a run of the baseline crane 10 % more CPU);
# the event loops' tick (20 ms), the system monitor (500 ms) and the nannies' memory check
# (100 ms) wake the scheduler, nannies and workers; at these intervals they still serve their
# purpose (blocked-loop warnings, the dashboard's plots, the memory limit)
QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}


class SweepError(RuntimeError):
    """A sweep that cannot run (FMU, output folder, cluster); the message says what to do."""


# --------------------------------------------------------------------------- the job

def rest_time(inputs, dt: float) -> float:
    """The time (s) from which every drive acceleration is zero, from the input table (row k
    holds over [t_k, t_k + dt])."""
    moving = np.flatnonzero(np.any([inputs[n][:-1] != 0.0 for n in INPUT_NAMES], axis=0))
    return float(inputs["time"][moving[-1]] + dt) if len(moving) else 0.0


def make_job(sweep: Sweep, fmu_path: Path, series: bool = False) -> Job:
    from fmpy import read_model_description

    data = Path(fmu_path).read_bytes()
    try:
        guid = read_model_description(str(fmu_path)).guid
    except Exception as e:
        raise SweepError(f"{fmu_path}: not a readable FMU: {e}") from None
    inputs = input_signal(sweep.drive, sweep.duration, sweep.step)
    return Job(data, hashlib.sha256(data).hexdigest(), guid, sweep.duration, sweep.step,
               inputs, rest_time(inputs, sweep.step), series)


# --------------------------------------------------------------------------- the table

def columns(sweep: Sweep) -> list[str]:
    return (["run", *(q.name for q in sweep.quantities), *sweep.metrics,
             "status", "error", "wall_time", "cpu_time", "worker", "fmu_guid"])


def _schema(sweep: Sweep):
    import pyarrow as pa

    types = {"run": pa.int64(), "status": pa.string(), "error": pa.string(),
             "worker": pa.string(), "fmu_guid": pa.string()}
    return pa.schema([(c, types.get(c, pa.float64())) for c in columns(sweep)])


def _complete_row(sweep: Sweep, row: dict) -> dict:
    """The row with the run's quantity values and NaN for the metrics of a failed run."""
    full = {c: row.get(c, float("nan")) for c in columns(sweep)}
    for q, v in zip(sweep.quantities, sweep.points[row["run"]]):
        full[q.name] = v
    return full


def _last_per_run(table):
    """One row per run (the last one written wins), by run index."""
    last = {r: k for k, r in enumerate(table["run"].to_pylist())}
    return table.take([last[r] for r in sorted(last)])


def _write_parquet(table, path: Path) -> None:
    import pyarrow.parquet as pq

    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    pq.write_table(table, tmp)
    os.replace(tmp, path)   # a reader (or a resumed sweep) never sees half a file


class _Store:
    """The output folder: manifest, part files as runs finish, series, the merged table."""

    def __init__(self, out: Path, sweep: Sweep):
        self.out, self.sweep = out, sweep
        self.parts = out / PARTS
        self.buffer: list[dict] = []
        self.last_flush = float("-inf")   # the first row goes to disk at once
        self.seq = 0

    def open(self, job: Job, restart: bool, progress) -> None:
        out = self.out
        manifest = out / MANIFEST
        if out.exists() and not out.is_dir():
            raise SweepError(f"--out {out}: exists and is not a folder")
        if out.exists() and any(out.iterdir()) and not manifest.is_file():
            raise SweepError(f"--out {out}: the folder is not empty and holds no {MANIFEST} "
                             f"(not a sweep's output); choose another --out")
        want = {"sweep": self.sweep.name, "file": str(self.sweep.path), "digest": self.sweep.digest(),
                "fmu_guid": job.guid, "fmu_sha256": job.fmu_sha256, "runs": len(self.sweep.points),
                "columns": columns(self.sweep)}
        if manifest.is_file():
            have = json.loads(manifest.read_text())
            changed = [k for k in ("digest", "fmu_guid", "fmu_sha256", "columns") if have.get(k) != want[k]]
            if changed and not restart:
                what = ("the FMU" if changed[0].startswith("fmu") else "the sweep definition")
                raise SweepError(f"--out {out}: holds a sweep with {what} different from this "
                                 f"one ({', '.join(changed)} differ); re-run with --restart to "
                                 f"discard those results, or choose another --out")
            if restart:
                progress(f"--restart: discarding the results in {out}")
                for name in (RESULTS, PARTS, SERIES, FIGURES):
                    p = out / name
                    shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
        out.mkdir(parents=True, exist_ok=True)
        self.parts.mkdir(exist_ok=True)
        tmp = manifest.with_name(f".{MANIFEST}.tmp")
        tmp.write_text(json.dumps(want, indent=2) + "\n")
        os.replace(tmp, manifest)

    def read(self):
        """Every row written so far (the merged table, then the parts in order; a run's last
        row wins), as a pyarrow Table."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = _schema(self.sweep)
        files = ([self.out / RESULTS] if (self.out / RESULTS).is_file() else []) + \
            sorted(self.parts.glob("part-*.parquet"))
        tables = [pq.read_table(f).select(schema.names).cast(schema) for f in files]
        return _last_per_run(pa.concat_tables(tables)) if tables else schema.empty_table()

    def add(self, row: dict) -> None:
        series = row.pop("series", None)
        if series is not None:
            import pyarrow as pa

            (self.out / SERIES).mkdir(exist_ok=True)
            table = pa.table({name: series[name] for name in series.dtype.names})
            _write_parquet(table, self.out / SERIES / f"run-{row['run']:06d}.parquet")
        self.buffer.append(_complete_row(self.sweep, row))
        if len(self.buffer) >= FLUSH_ROWS or time.monotonic() - self.last_flush >= FLUSH_SECONDS:
            self.flush()

    def flush(self) -> None:
        import pyarrow as pa

        if self.buffer:
            self.seq += 1
            name = f"part-{time.time_ns():020d}-{os.getpid()}-{self.seq:06d}.parquet"
            _write_parquet(pa.Table.from_pylist(self.buffer, schema=_schema(self.sweep)),
                           self.parts / name)
            self.buffer = []
        self.last_flush = time.monotonic()

    def merge(self):
        """Write results.parquet (one row per run, by run index), drop the parts and return
        the table."""
        self.flush()
        table = self.read()
        _write_parquet(table, self.out / RESULTS)
        shutil.rmtree(self.parts, ignore_errors=True)
        return table


class _Memory:
    """Rows kept in memory (no output folder)."""

    def __init__(self, sweep: Sweep):
        self.sweep, self.rows = sweep, []

    def add(self, row: dict) -> None:
        row.pop("series", None)
        self.rows.append(_complete_row(self.sweep, row))

    def flush(self) -> None:
        pass

    def merge(self):
        import pyarrow as pa

        return _last_per_run(pa.Table.from_pylist(self.rows, schema=_schema(self.sweep)))


# --------------------------------------------------------------------------- execution

def _run_serial(job: Job, sweep: Sweep, todo, store, progress, bar) -> None:
    shown = _ProgressBar(len(todo)) if bar else None
    for i in todo:
        row = run_one(job, i, sweep.start_values(i))
        store.add(row)
        if shown is not None:
            shown.update(row["status"] == "ok")
        if row["status"] != "ok":
            progress(f"run {i} failed: {row['error']}")


def local_cluster(workers=None):
    """The sweep's LocalCluster: ``workers`` worker processes (default one per core) of one
    thread each, configured by QUIET_CLUSTER (its nannies pass the configuration on to the
    worker processes)."""
    import dask
    from dask.distributed import LocalCluster

    with dask.config.set(QUIET_CLUSTER):
        return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                            processes=True, silence_logs=logging.ERROR, dashboard_address=":0")


def _client(workers, scheduler, progress):
    from dask.distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except Exception as e:
            raise SweepError(f"--scheduler {scheduler}: cannot connect: {e}") from None
        return client, None
    cluster = local_cluster(workers)
    return Client(cluster), cluster


class _ProgressBar:
    """A text progress bar on stderr: runs done of the sweep's, failed, elapsed time. Dask's
    own (``distributed.progress``) tracks a fixed set of futures given up front, which a
    sweep that submits its runs window by window does not have."""

    WIDTH = 30

    def __init__(self, total: int):
        self.total, self.done, self.failed = total, 0, 0
        self.t0 = self.shown = time.monotonic()
        self.tty = sys.stderr.isatty()
        self.step = 0   # tenths shown (not a terminal: a line every 10 %)

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        now = time.monotonic()
        tenth = 10 * self.done // self.total
        if (self.tty and now - self.shown >= PROGRESS_INTERVAL) or tenth > self.step \
                or self.done == self.total:
            self.shown, self.step = now, tenth
            filled = self.WIDTH * self.done // self.total
            print(f"{chr(13) if self.tty else ''}[{'#' * filled}{' ' * (self.WIDTH - filled)}] "
                  f"{self.done}/{self.total} runs, {self.failed} failed, {now - self.t0:.0f} s",
                  end="" if self.tty and self.done < self.total else "\n", file=sys.stderr,
                  flush=True)


def _window(client) -> int:
    """How many runs are submitted at a time: enough to keep every worker thread's queue
    full, bounded so that the client's memory does not grow with the sweep (Dask keeps
    about 14 KiB per future in the client: 4,000 runs submitted at once cost it 57 MiB)."""
    threads = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values())
    return max(WINDOW_MIN, WINDOW_PER_THREAD * threads)


def _run_dask(job: Job, sweep: Sweep, todo, store, progress, workers, scheduler, bar) -> None:
    import itertools

    from dask.distributed import as_completed

    client, cluster = _client(workers, scheduler, progress)
    try:
        n_workers = len(client.scheduler_info().get("workers", {}))
        progress(f"Dask: {n_workers} worker(s) at {client.scheduler.address}; dashboard "
                 f"{client.dashboard_link}")
        if n_workers == 0:
            client.wait_for_workers(1, timeout=60)
        shared = client.scatter(job, broadcast=True)
        digest = sweep.digest()
        pending = iter(todo)

        def submit(n: int):
            runs = list(itertools.islice(pending, n))
            return client.map(run_one, [shared] * len(runs), runs,
                              [sweep.start_values(i) for i in runs],
                              key=[f"crane-run-{digest}-{i}" for i in runs], retries=0) if runs else []

        window = _window(client)
        first = submit(window)
        in_flight = len(first)
        shown = _ProgressBar(len(todo)) if bar else None
        # with_results: the results come with the futures, fetched by the client's event loop
        # (not one blocking round trip per run from this thread)
        finished = as_completed(first, with_results=True, raise_errors=False)
        del first
        for future, result in finished:
            i = int(future.key.rsplit("-", 1)[1])
            if future.status == "finished":
                row = result
            else:  # the run's worker died under it (a crash in the FMU) or the task was lost
                row = {"run": i, "status": "failed", "fmu_guid": job.guid, "worker": "",
                       "error": f"the run's worker failed: {result!r}"}
            future.release()
            in_flight -= 1
            if in_flight <= window // 2:   # refill in batches: one message to the scheduler each
                more = submit(window - in_flight)
                finished.update(more)
                in_flight += len(more)
            store.add(row)
            if shown is not None:
                shown.update(row["status"] == "ok")
            if row["status"] != "ok":
                progress(f"run {i} failed: {row['error']}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def sweep_table(sweep_file, out=None, workers=None, scheduler=None, fmu=None, series=False,
                restart=False, progress=None, bar=False, figures=True):
    """Run a sweep and return its table as a pyarrow Table (one row per run, by run index);
    the arguments are :func:`sweep`'s. pandas is never imported."""
    from ..common.fmus import FmuNotFound as RunnerError, ensure_fmu

    say = progress or (lambda msg: None)
    sw = sweep_file if isinstance(sweep_file, Sweep) else load_sweep(sweep_file)
    if series and out is None:
        raise SweepError("series=True needs an output folder (out)")
    if workers is not None and workers < 0:
        raise SweepError(f"workers must be >= 0, got {workers}")
    try:
        fmu_path = ensure_fmu(fmu, say)
    except RunnerError as e:
        raise SweepError(str(e)) from None
    job = make_job(sw, fmu_path, series)
    if out is None:
        store, todo = _Memory(sw), list(range(len(sw.points)))
    else:
        store = _Store(Path(out), sw)
        store.open(job, restart, say)
        have = store.read()
        done = {r for r, s in zip(have["run"].to_pylist(), have["status"].to_pylist()) if s == "ok"}
        todo = [i for i in range(len(sw.points)) if i not in done]
        if done:
            say(f"resuming {sw.name}: {len(done)} of {len(sw.points)} runs done, "
                f"{len(todo)} to compute")
    say(f"{sw.name}: {len(todo)} run(s) of {sw.duration:g} s through {fmu_path.name} "
        f"(GUID {job.guid})")
    t0 = time.perf_counter()
    try:
        if not todo:
            pass
        elif scheduler is None and workers == 0:
            _run_serial(job, sw, todo, store, say, bar)
        else:
            _run_dask(job, sw, todo, store, say, workers, scheduler, bar)
    finally:
        store.flush()
    table = store.merge()
    failed = sum(s != "ok" for s in table["status"].to_pylist())
    say(f"{sw.name}: {len(table) - failed} ok, {failed} failed, {time.perf_counter() - t0:.1f} s")
    if out is not None and figures:
        draw_figures(sw, Path(out))
    return table


def draw_figures(sw: Sweep, out: Path) -> None:
    """Draw the figures of the sweep whose results are in ``out`` into ``out/figures``, in a
    child process: matplotlib and pandas would stay in the client's memory for good."""
    proc = subprocess.run([sys.executable, "-m", "crane_scenarios.sweeps.figures",
                           str(out / RESULTS), str(out / FIGURES)],
                          input=pickle.dumps(sw), capture_output=True)
    if proc.returncode != 0:
        raise SweepError(f"drawing the figures into {out / FIGURES} failed:\n"
                         f"{proc.stderr.decode(errors='replace')[-3000:]}")


def sweep(sweep_file, out=None, workers=None, scheduler=None, fmu=None, series=False,
          restart=False, progress=None, bar=False, figures=True):
    """Run a sweep and return its table (pandas DataFrame, one row per run, by run index).

    sweep_file: a sweep TOML file or a loaded :class:`Sweep`; out: output folder (None: keep
    the rows in memory, write nothing); workers: LocalCluster size (None: one per core, 0:
    serially in this process); scheduler: address of a running Dask scheduler (instead of a
    LocalCluster); fmu: FMU file (default: the project's, built if missing or stale);
    series: also write each run's time series (needs out); restart: discard the results in
    out instead of resuming; progress: callable for messages; bar: a progress bar on stderr;
    figures: draw the figures into out/figures.
    """
    return sweep_table(sweep_file, out, workers, scheduler, fmu, series, restart, progress,
                       bar, figures).to_pandas()


__all__ = ["sweep", "sweep_table", "local_cluster", "SweepError", "METRICS", "load_sweep"]
