"""What the FMU tests share: fmpy's log for the whole process, piecewise-constant drives, and
a libcosim run in a child process.

fmpy routes every FMI 2.0 log message of the process through one native proxy that calls the
Python logger registered last; a logger passed to ``simulate_fmu`` stays that target after its
ctypes wrapper is freed, and the next message crashes the process (README, "Errors", the
fmpy pitfall). So the tests never pass ``logger=`` for FMI 2.0: :func:`route_fmi2_log` points
the proxy at one logger kept alive for the process. FMI 3.0 instances take
:func:`fmi3_logger` at instantiation.

Drives are given as pieces ``((start_ms, (a_girder, a_trolley1, a_trolley2)), ...)``, each
constant (m/s2) from its start (ms) on.
"""
from __future__ import annotations

import ctypes
import json
import subprocess
import sys

import numpy as np
from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

import crane

INPUT_NAMES = tuple(i.name for i in crane.INPUTS)

# --------------------------------------------------------------------------- fmpy's log

LOG: list[tuple[int, str]] = []   # (status, message) of every instance
_KEEP_ALIVE = []


def route_fmi2_log(sink: list = LOG) -> list:
    """Point fmpy's FMI 2.0 logger proxy, for the process, at sink, which then collects
    (status, message); sink cleared and returned."""
    def log(env, instance, status, category, message):
        sink.append((status, message.decode(errors="replace")))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(callbacks))
    _KEEP_ALIVE.append(callbacks)
    sink.clear()
    return sink


def fmi3_logger(env, status, category, message):
    LOG.append((status, message.decode(errors="replace")))


def logged(status=None) -> str:
    """LOG's messages (of one status, or all), one per line."""
    return "\n".join(m for s, m in LOG if status is None or s == status)


# --------------------------------------------------------------------------- drives

def accel_of(pieces):
    """The accelerations (m/s2) at time t (s) of the pieces."""
    def accel(t):
        ms = round(t * 1000.0)
        value = pieces[0][1]
        for start, a in pieces:
            if ms >= start:
                value = a
        return value
    return accel


def input_signal(pieces, t_end):
    """The pieces as an fmpy input signal up to t_end (s): a repeated time point at each
    corner."""
    rows = [(0.0, *pieces[0][1])]
    for (_, before), (start, after) in zip(pieces, pieces[1:]):
        rows += [(start / 1000.0, *before), (start / 1000.0, *after)]
    rows.append((t_end, *pieces[-1][1]))
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in INPUT_NAMES])


# --------------------------------------------------------------------------- libcosim

LIBCOSIM = r"""
import json, sys
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

fmu, vr_in, vr_out, changes, t_end = json.loads(sys.stdin.read())
log_output_level(CosimLogLevel.WARNING)
ex = CosimExecution.from_step_size(step_size=10_000_000)  # 10 ms in ns
slave = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="crane"))
manipulator = CosimManipulator.create_override()
ex.add_manipulator(manipulator)
observer = CosimObserver.create_time_series(buffer_size=10000)
ex.add_observer(observer)
for v in vr_out:
    observer.start_time_series(slave, v, CosimVariableType.REAL)
for t, a in changes:  # a constant from t (ns) on
    if t > 0:
        assert ex.simulate_until(target_time=t)
    manipulator.slave_real_values(slave, [vr_in], [a])
assert ex.simulate_until(target_time=t_end)
n = t_end // 10_000_000  # steps 1..n (libcosimpy trims samples at step number 0)
series = [observer.time_series_real_samples(slave, v, from_step=1, sample_count=n) for v in vr_out]
print(json.dumps({"times": list(series[0][0]), "steps": list(series[0][1]),
                  "values": [list(s[2]) for s in series]}))
"""


def run_libcosim(fmu, girder_pieces, vr_in: int, vr_out, t_end: float) -> dict:
    """libcosim (libcosimpy, in a child process: a crash there is a failed test, not a dead
    session) steps fmu at 10 ms to t_end (s), setting input vr_in to the girder accelerations
    of the pieces; {"times" (ns), "steps", "values" (one list per vr_out)} of steps 1..n."""
    changes = [(start * 1_000_000, a[0]) for start, a in girder_pieces if start < t_end * 1000]
    payload = [str(fmu), vr_in, list(vr_out), changes, int(round(t_end * 1e9))]
    done = subprocess.run([sys.executable, "-c", LIBCOSIM], input=json.dumps(payload),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])
