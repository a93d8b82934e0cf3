"""One run of a sweep, in whichever process executes it (a Dask worker or the client).

The FMU travels as bytes inside the :class:`Job` (scattered once to every worker), so a
worker needs no shared file system and no checkout, only this package installed. Each
executing thread unpacks and instantiates the FMU once, then reuses the instance across
runs with ``reset()`` (fmpy's ``simulate_fmu(fmu_instance=...)`` terminates but does not
free it); an instance whose reset fails is freed and replaced.
"""
from __future__ import annotations

import atexit
import os
import shutil
import socket
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crane.outputs import OUTPUT_NAMES

from . import metrics as sweep_metrics


@dataclass(frozen=True)
class Job:
    """What every run of a sweep shares: the FMU and the experiment."""

    fmu_bytes: bytes
    fmu_sha256: str
    guid: str
    duration: float        # s
    step: float            # s, communication step
    inputs: np.ndarray     # fmpy input table: time and the three drive accelerations
    t_rest: float          # s, every drive at rest from here on
    series: bool           # return the time series too


_local = threading.local()


def _log(*args):
    """The FMU's logger, one for every instance of the process: fmpy's logger proxy keeps
    only the latest registered function, so a logger per instance would receive the
    messages of another. Messages of status warning or worse go to the running thread's
    current run (FMI 2: (component, instance, status, category, message); FMI 3: (env,
    status, category, message))."""
    status, message = args[-3], args[-1]
    messages = getattr(_local, "messages", None)
    if status >= 1 and messages is not None:
        messages.append(message.decode("utf-8", "replace") if isinstance(message, bytes)
                        else str(message))


class _Instance:
    """An unpacked FMU and one instance of it."""

    def __init__(self, job: Job):
        from fmpy import extract, instantiate_fmu, read_model_description

        self.dir = Path(tempfile.mkdtemp(prefix="crane-sweep-fmu-"))
        fmu_file = self.dir / "model.fmu"
        fmu_file.write_bytes(job.fmu_bytes)
        self.unzipdir = extract(str(fmu_file), str(self.dir / "unpacked"))
        self.md = read_model_description(self.unzipdir)
        self.starts = {v.name: v.start for v in self.md.modelVariables}
        self.fmu = instantiate_fmu(self.unzipdir, self.md, fmi_type="CoSimulation", logger=_log)
        self.fresh = True
        atexit.register(self.close)

    def ready(self) -> None:
        """Reset the instance for the next run (the first run uses it as instantiated)."""
        if not self.fresh:
            self.fmu.reset()
        self.fresh = False

    def close(self) -> None:
        fmu, self.fmu = self.fmu, None
        if fmu is not None:
            try:
                fmu.freeInstance()
            except Exception:
                pass
        shutil.rmtree(self.dir, ignore_errors=True)


def _instance(job: Job) -> _Instance:
    cache = getattr(_local, "instances", None)
    if cache is None:
        cache = _local.instances = {}
    inst = cache.get(job.fmu_sha256)
    if inst is not None:
        try:
            inst.ready()
            return inst
        except Exception:
            inst.close()
    inst = cache[job.fmu_sha256] = _Instance(job)
    inst.ready()
    return inst


def _elastic(starts: dict, start_values: dict) -> bool:
    n = {k: int(start_values.get(k, starts.get(k)) or 0) for k in ("girder.modes", "rope.modes")}
    return n["girder.modes"] > 0 or n["rope.modes"] > 0


def run_one(job: Job, index: int, start_values: dict) -> dict:
    """Run ``index`` of the sweep: a results row (metrics or the error) and, with
    ``job.series``, the time series under ``"series"``. Never raises for a failing run."""
    from fmpy import simulate_fmu

    t0, c0 = time.perf_counter(), time.process_time()
    messages = _local.messages = []
    row = {"run": index, "status": "ok", "error": "", "fmu_guid": job.guid,
           "worker": f"{socket.gethostname()}:{os.getpid()}"}
    series = None
    try:
        inst = _instance(job)
        result = simulate_fmu(
            inst.unzipdir, model_description=inst.md, fmu_instance=inst.fmu, validate=False,
            fmi_type="CoSimulation", start_time=0.0, stop_time=job.duration,
            step_size=job.step, output_interval=job.step, start_values=dict(start_values),
            input=job.inputs, output=list(OUTPUT_NAMES))
        n_expected = int(round(job.duration / job.step)) + 1
        if len(result) != n_expected:   # fmi2Discard: fmpy stops early without raising
            raise RuntimeError(f"the FMU stopped at t = {result['time'][-1]:g} s of "
                               f"{job.duration:g} s")
        row.update(sweep_metrics.measure(result, job.t_rest, _elastic(inst.starts, start_values)))
        if job.series:
            series = np.asarray(result).astype([(n, float) for n in result.dtype.names])
    except Exception as e:
        detail = "; ".join(messages)
        row["status"] = "failed"
        row["error"] = f"{e}" + (f" -- {detail}" if detail else "")
    row["wall_time"] = time.perf_counter() - t0
    row["cpu_time"] = time.process_time() - c0   # below wall_time: the core was shared
    if series is not None:
        row["series"] = series
    return row
