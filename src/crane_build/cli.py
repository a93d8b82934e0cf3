"""``python build_fmu.py [--out DIR]``: every FMU of the project into DIR (default ``dist``).

- ``ElasticDualTrolleyCrane.fmu``: the crane's pythonfmu FMU (FMI 2.0, runs in Python hosts);
- ``standalone/ElasticDualTrolleyCrane.fmu`` and ``standalone/ElasticDualTrolleyCrane-fmi3.fmu``:
  the standalone C FMUs (FMI 2.0 and 3.0, Linux and Windows binaries, no Python);
- ``standalone/AntiSwayController.fmu`` and ``standalone/AntiSwayController-fmi3.fmu``: the
  anti-sway controller, the same way (its C library on the same FMI layers).

Library use (the scenario runner rebuilds a missing or stale FMU)::

    from crane_build import build, is_stale
    if is_stale(path):
        build(path.parent)

:func:`build` runs the build in a child process: pythonfmu imports the slave module into
the process that builds, and a Python process imports an FMU's slave module only once, so
a process that built the FMU in-process would afterwards run the source tree's slave
instead of the one inside the FMU it loads.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import zipfile
from pathlib import Path

from . import sources
from .pythonfmu import FMU_FILENAME, BuildError

DEFAULT_OUT = Path("dist")


def is_stale(fmu_path) -> bool:
    """True if the FMU is missing, not a zip file, or older than a file it is built from."""
    fmu_path = Path(fmu_path)
    if not fmu_path.is_file() or not zipfile.is_zipfile(fmu_path):
        return True
    built = fmu_path.stat().st_mtime
    return any(p.stat().st_mtime > built for p in sources.all_files())


def build(out_dir=DEFAULT_OUT) -> Path:
    """Build every FMU into ``out_dir`` in a child process (see the module doc); return the
    path of the crane's pythonfmu FMU there. Raises :class:`BuildError`."""
    out_dir = Path(out_dir).resolve()
    proc = subprocess.run([sys.executable, "-m", "crane_build", "--out", str(out_dir)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"building the FMUs failed:\n{proc.stdout}{proc.stderr}".rstrip())
    return out_dir / FMU_FILENAME


def build_all(out_dir: Path) -> list[Path]:
    """Every FMU into out_dir, in this process; their paths."""
    from . import controller, pythonfmu, standalone

    return [pythonfmu.build_crane(out_dir), *standalone.build_crane(out_dir),
            *controller.build(out_dir)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="build_fmu.py", description=__doc__.split("\n")[0])
    parser.add_argument("--out", metavar="DIR", type=Path, default=DEFAULT_OUT,
                        help=f"folder to write the FMUs to (default: {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    try:
        paths = build_all(args.out.resolve())
    except (BuildError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print("\n".join(map(str, paths)))
    return 0
