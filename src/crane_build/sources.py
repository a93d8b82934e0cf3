"""Where the FMUs' sources are (package data, so an installed copy builds as a checkout
does), the files a built FMU depends on, and the metadata every FMU carries."""
from __future__ import annotations

from importlib import metadata
from pathlib import Path

import crane
from crane import native_build, native_control

from . import fmi as _fmi
from . import slaves as _slaves

CRANE_DIR = Path(crane.__file__).resolve().parent       # the model package
CORE_DIR = native_build.CORE_DIR                        # the C core (fmu_src/core)
CONTROL_DIR = native_control.CONTROL_DIR                # the controller's C (fmu_src/control)
FMI_DIR = Path(_fmi.__file__).resolve().parent          # the FMI layers (fmu_src/fmi)
SLAVES_DIR = Path(_slaves.__file__).resolve().parent    # the pythonfmu slaves (fmu_src/slaves)
BUILD_DIR = Path(__file__).resolve().parent             # this package
DISTRIBUTION = "elastic-dual-trolley-crane"
AUTHOR = "Elastic dual-trolley crane project"


def _ignored(path: Path) -> bool:
    return any(part == "__pycache__" or part.startswith(".") for part in path.parts) \
        or path.suffix in (".pyc", ".pyo") or path.name.startswith(native_build.LIBRARY_PREFIX) \
        or path.name.startswith(native_control.LIBRARY_PREFIX)


def package_files(folder: Path) -> list[Path]:
    """The files of a source folder that go into an FMU (no caches, no compiled cores)."""
    return sorted(p for p in folder.rglob("*") if p.is_file() and not _ignored(p.relative_to(folder)))


def all_files() -> list[Path]:
    """Every file the FMUs are built from: a built FMU older than one of them is stale."""
    return [f for d in (CRANE_DIR, CORE_DIR, CONTROL_DIR, FMI_DIR, SLAVES_DIR, BUILD_DIR)
            for f in package_files(d)]


def model_meta(model_name: str, description: str) -> dict[str, str]:
    """The modelDescription's root attributes, from the installed distribution's metadata."""
    try:
        meta = metadata.metadata(DISTRIBUTION)
        version, license_ = meta["Version"], meta.get("License") or "MIT"
        author = meta.get("Author") or AUTHOR
    except metadata.PackageNotFoundError:   # run from a checkout that is not installed
        version, license_, author = "0.0.0", "MIT", AUTHOR
    return {"modelName": model_name, "description": description, "author": author,
            "version": version, "license": license_, "copyright": f"{author}, {license_} license"}
