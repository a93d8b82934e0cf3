"""Helpers of the standalone FMUs' tests (test_standalone_fmu.py, test_fmi3.py): the runs
they compare and the C hosts (tests/c_host/standalone_host{2,3}.c) for Linux and, under wine,
Windows. The log of fmpy's instances and the drives come from fmi.py.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import crane
from support.fmi import (INPUT_NAMES, LOG, accel_of, fmi3_logger, input_signal,  # noqa: F401
                         logged, route_fmi2_log)
from crane import toolchain
from crane_build import standalone

from support import ROOT  # noqa: E402
HOST_DIR = ROOT / "tests" / "c_host"
OUTPUT_NAMES = crane.OUTPUT_NAMES
UNITS = {o.name: o.unit for o in crane.OUTPUTS}
DT = 0.01
ERROR = 3   # fmi2Error, fmi3Error

# --------------------------------------------------------------------------- runs

A_BASE = 0.133 / 15.0
# Piecewise-constant accelerations (girder, trolley 1, trolley 2) in m/s2 from a start time
# in ms on, corners on the 10-ms grid: the paper's girder travel (trapezoid velocity, 0 to
# 0.133 m/s over 15 s, cruise, back to 0 at 60 s) ...
GIRDER_TRAVEL = ((0, (A_BASE, 0.0, 0.0)), (15000, (0.0, 0.0, 0.0)), (45000, (-A_BASE, 0.0, 0.0)))
# ... and girder travel while the trolleys move by 1 m and 2 m along the span (unequal).
MIXED = ((0, (A_BASE, 0.01, 0.02)), (10000, (A_BASE, -0.01, -0.02)), (15000, (0.0, -0.01, -0.02)),
         (20000, (0.0, 0.0, 0.0)), (45000, (-A_BASE, 0.0, 0.0)))

# the validation's stiff girder and ropes (EI = 4.5e5 N m2, EA = 2.8e5 N)
STIFF = {"girder.EIw": 4.5e5, "girder.EIv": 4.5e5, "rope1.EA": 2.8e5, "rope2.EA": 2.8e5}

# The crane variants of the verification (FMU parameter names).
VARIANTS = {
    # the paper's baseline crane, girder travel, from equilibrium
    "baseline": ({}, GIRDER_TRAVEL),
    # the validation's stiff crane, its fast modes
    "stiff": ({**STIFF, "init.thetaX1": 0.05, "init.thetaX2": 0.05}, GIRDER_TRAVEL),
    # unequal ropes, trolleys and initial angles, undeformed start, more modes, damping
    "asymmetric": ({"rope1.l": 3.0, "rope2.l": 4.0, "rope1.EA": 1.4e3, "trolley1.m": 0.3,
                    "trolley1.x0": 3.5, "init.thetaY1": 0.03, "init.equilibrium": False,
                    "girder.modes": 4, "rope.modes": 2, "girder.zeta": 0.01}, MIXED),
    # the option that changes the model (modes.dampAbove), on the stiff crane with rope modes
    "damped modes": ({**STIFF, "rope.modes": 2, "modes.dampAbove": 5.0}, MIXED),
}


def step_inputs(pieces, n_steps, dt=DT) -> np.ndarray:
    """The accelerations held over each of n_steps communication steps."""
    accel = accel_of(pieces)
    return np.array([accel(k * dt) for k in range(n_steps)])


def direct_solve(fmi_parameters: dict, pieces, t_end: float):
    """The model core run directly from Python (crane.simulate), every DT: steps end at
    DT * k, the inputs are accel_of(pieces) (exact; fmpy's simulate_fmu interpolates its
    input signal, which can change an input by a unit in the last place)."""
    return crane.simulate(crane.Parameters.from_fmi(fmi_parameters), t_end, DT, accel_of(pieces))


def fmi_loop(unzipped: str, md, fmi_parameters: dict, pieces, t_end: float) -> dict:
    """The FMU (FMI 2.0 or 3.0) stepped by fmpy's FMI calls as direct_solve steps the model:
    doStep(DT k, DT (k + 1) - DT k), the inputs accel_of(pieces)(DT k) set before."""
    from fmpy.simulation import apply_start_values, instantiate_fmu

    slave = instantiate_fmu(unzipped, md, logger=fmi3_logger if md.fmiVersion.startswith("3") else None)
    fmi3 = md.fmiVersion.startswith("3")
    get, put = (slave.getFloat64, slave.setFloat64) if fmi3 else (slave.getReal, slave.setReal)
    if fmi3:
        assert apply_start_values(slave, md, fmi_parameters) == {}
        slave.enterInitializationMode(startTime=0.0)
    else:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        assert apply_start_values(slave, md, fmi_parameters) == {}
    slave.exitInitializationMode()
    out_vr, in_vr = [o.vr for o in crane.OUTPUTS], [i.vr for i in crane.INPUTS]
    times = DT * np.arange(int(round(t_end / DT)) + 1)
    accel, rows = accel_of(pieces), [get(out_vr)]
    for t, t_next in zip(times[:-1], times[1:]):
        put(in_vr, list(accel(t)))
        slave.doStep(t, t_next - t)
        rows.append(get(out_vr))
    slave.terminate()
    slave.freeInstance()
    data = np.array(rows)
    return {"time": times, **{n: data[:, i] for i, n in enumerate(OUTPUT_NAMES)}}


def max_error(result, reference) -> tuple[float, str]:
    """Largest difference over every output: absolute in m and rad, relative to the output's
    largest magnitude (at least 1) in other units; and the output where it is."""
    worst = (0.0, "")
    for name in OUTPUT_NAMES:
        a, b = np.asarray(result[name], dtype=float), np.asarray(reference[name], dtype=float)
        scale = 1.0 if UNITS[name] in ("m", "rad") else max(1.0, float(np.max(np.abs(b))))
        err = float(np.max(np.abs(a - b))) / scale
        worst = max(worst, (err, name))
    return worst


# --------------------------------------------------------------------------- C hosts

def compile_linux_host(version: int, out: Path) -> Path:
    """tests/c_host/standalone_host{version}.c for Linux, with the FMUs' toolchain (zig)."""
    return toolchain.compile_executable(toolchain.LINUX, [HOST_DIR / f"standalone_host{version}.c"],
                                        [standalone.fmi_headers()], out, ("-std=c99", "-ldl"))


def compile_windows_host(version: int, out: Path) -> Path:
    """The same host for Windows (x86-64), with the toolchain of the FMUs (zig)."""
    return toolchain.compile_executable(toolchain.WINDOWS, [HOST_DIR / f"standalone_host{version}.c"],
                                        [standalone.fmi_headers()], out)


def host_arguments(md, folder: str, inputs_csv: str, start_values: dict | None = None,
                   stop: float = 10.0, save_at: int | None = None) -> list[str]:
    """The host's command line for the FMU md extracted in folder (see standalone_host.h)."""
    by_name = {v.name: v for v in md.modelVariables}
    args = ["--dir", folder, "--id", md.coSimulation.modelIdentifier, "--token", md.guid,
            "--outputs", ",".join(str(by_name[n].valueReference) for n in OUTPUT_NAMES),
            "--inputs-vr", ",".join(str(by_name[n].valueReference) for n in INPUT_NAMES),
            "--inputs", inputs_csv, "--stop", repr(stop), "--step", repr(DT)]
    for name, value in (start_values or {}).items():
        v = by_name[name]
        kind = {"Real": "--real", "Float64": "--real", "Integer": "--int", "Int32": "--int",
                "Boolean": "--bool"}[v.type]
        args += [kind, f"{v.valueReference}={float(value)!r}"]
    if save_at is not None:
        args += ["--save-at", str(save_at)]
    return args


def write_inputs(path: Path, values: np.ndarray) -> Path:
    path.write_text("".join(",".join(repr(float(x)) for x in row) + "\n" for row in values))
    return path


def parse_host(stdout: str) -> tuple[dict, dict]:
    """(outputs by name over time, with "time"; the values of the host's KEY value lines,
    a list per KEY)."""
    rows, flags = [], {}
    for line in stdout.splitlines():
        line = line.strip()
        if line[:1].isdigit() or line[:1] == "-":
            rows.append([float(x) for x in line.split(",")])
        elif line:
            key, _, value = line.partition(" ")
            flags.setdefault(key, []).append(value)
    data = np.array(rows)
    result = {"time": data[:, 0]} if rows else {}
    result.update({n: data[:, i + 1] for i, n in enumerate(OUTPUT_NAMES)} if rows else {})
    return result, flags


# --------------------------------------------------------------------------- wine

WINE_CANDIDATES = ("/usr/lib/wine/wine64", "wine64", "wine")


class Wine:
    """Debian's wine64, headless, with its own prefix: runs Windows programs of the tests."""

    def __init__(self, prefix: Path):
        found = [c for c in WINE_CANDIDATES if shutil.which(c)]
        if not found:
            message = ("wine64 is not installed (Debian: apt-get install --no-install-recommends "
                       "wine64), so the Windows binaries cannot run here")
            if os.environ.get("CI"):
                pytest.fail(f"{message}; CI must install it (.ci/run)", pytrace=False)
            pytest.skip(message)
        self.wine = shutil.which(found[0])
        server = Path(self.wine).with_name("wineserver")
        self.server = str(server) if server.exists() else (shutil.which("wineserver") or "wineserver")
        self.env = dict(os.environ, WINEPREFIX=str(prefix), WINEDEBUG="-all",
                        WINEDLLOVERRIDES="mscoree,mshtml=")
        # wine must be up before a run whose output is captured, or that run waits on the
        # server it starts, which inherits the pipes
        quiet = dict(stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        subprocess.run([self.server, "-p"], env=self.env, **quiet)
        subprocess.run([self.wine, "wineboot", "--init"], env=self.env, timeout=300, **quiet)

    @staticmethod
    def path(p: Path) -> str:
        """A Linux path as wine's Windows programs see it (drive Z: is /)."""
        return "Z:" + str(Path(p).resolve()).replace("/", "\\")

    def run(self, exe: Path, args, timeout=300) -> subprocess.CompletedProcess:
        return subprocess.run([self.wine, str(exe), *args], env=self.env, capture_output=True,
                              text=True, timeout=timeout, stdin=subprocess.DEVNULL)

    def stop(self) -> None:
        subprocess.run([self.server, "-k"], env=self.env, stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
