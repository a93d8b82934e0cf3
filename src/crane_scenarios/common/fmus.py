"""The FMUs a study runs: given by the user, or the project's, built into ``dist/`` (in the
current folder) when missing or older than their sources.

The defaults are the standalone FMI 2.0 crane and controller FMUs (C behind FMI, no Python:
the fastest); the pythonfmu FMU gives the same results (tested) and can be chosen with
``--fmu``.
"""
from __future__ import annotations

import time
from pathlib import Path

DIST = Path("dist")
CRANE = "standalone/ElasticDualTrolleyCrane.fmu"
CONTROLLER = "standalone/AntiSwayController.fmu"


class FmuNotFound(RuntimeError):
    """The FMU could not be found or built; the message says which and why."""


def default_fmu_path(relative: str = CRANE) -> Path:
    """Where the build puts one of the project's FMUs (relative: its path under dist/)."""
    return (DIST / relative).resolve()


def ensure_fmu(path=None, progress=print, relative: str = CRANE) -> Path:
    """The FMU to run: path if given (must exist), else the project's FMU, rebuilt if it is
    missing or older than its sources."""
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise FmuNotFound(f"FMU not found: {path}")
        return path
    return ensure_fmus((relative,), progress)[0]


def ensure_fmus(relatives=(CRANE, CONTROLLER), progress=print) -> tuple[Path, ...]:
    """The project's FMUs (paths under dist/), all rebuilt if one is missing or stale."""
    from crane_build import build, is_stale

    paths = tuple(default_fmu_path(r) for r in relatives)
    if any(is_stale(p) for p in paths):
        progress(f"building the FMUs into {DIST.resolve()} (missing or older than their sources) ...")
        t0 = time.perf_counter()
        try:
            build(DIST)
        except Exception as e:
            raise FmuNotFound(f"building the FMUs failed: {e}") from None
        progress(f"built the FMUs in {time.perf_counter() - t0:.1f} s")
    return paths
