"""The plain FMI 2.0 C host (tests/c_host/fmi2_host.c): compiled with zig, run with a clean
environment (no venv, no PYTHONPATH), its output parsed."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from crane import toolchain

from . import ROOT

HOST_SRC = ROOT / "tests" / "c_host" / "fmi2_host.c"


def compile_host(out: Path) -> Path:
    return toolchain.compile_executable(toolchain.LINUX, [HOST_SRC], [], out, ("-ldl",))


def clean_env(home: Path, **extra: str) -> dict[str, str]:
    home.mkdir(parents=True, exist_ok=True)
    return {"PATH": "/usr/bin:/bin", "HOME": str(home), **extra}


def run_host(host: Path, fmu_dir: Path, home: Path, *args: str, env_extra: dict | None = None,
             timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([str(host), *args, str(fmu_dir)], env=clean_env(home, **(env_extra or {})),
                          capture_output=True, text=True, timeout=timeout)


def parse_host_output(stdout: str) -> tuple[list[str], dict[int, np.ndarray]]:
    """The host's CSV lines: the column names, and each instance's rows."""
    names: list[str] = []
    rows: dict[int, list[list[float]]] = {}
    for line in stdout.splitlines():
        if line.startswith("# "):
            names = line[2:].split(",")
        elif line[:1].isdigit():
            fields = line.split(",")
            rows.setdefault(int(fields[0]), []).append([float(x) for x in fields[1:]])
    return names, {k: np.array(v) for k, v in rows.items()}


def write_inputs(path: Path, values: np.ndarray, names) -> Path:
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in values:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    return path
