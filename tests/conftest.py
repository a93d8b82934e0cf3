"""The project's FMUs, built once per test session by the command users run.

``python build_fmu.py --out DIR`` writes every FMU of the project into DIR. The session runs
it once, into a temporary folder (never into the checkout's ``dist/``), and every test takes
its FMU from there: ``built_fmus`` is that folder, ``crane_fmu`` the path of the pythonfmu
co-simulation FMU in it. Another FMU of the same build gets a fixture of the same form,
``_built(built_fmus, "relative/path.fmu")``.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from support import ROOT

CRANE_FMU = "ElasticDualTrolleyCrane.fmu"


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory) -> Path:
    """The output folder of one ``python build_fmu.py --out DIR`` run (or, to rerun tests
    quickly during development, the folder CRANE_TEST_FMUS names: a build of the same
    sources)."""
    if os.environ.get("CRANE_TEST_FMUS"):
        return Path(os.environ["CRANE_TEST_FMUS"])
    out = tmp_path_factory.mktemp("built_fmus")
    proc = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", str(out)],
                          cwd=str(ROOT), capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(f"python build_fmu.py --out {out} failed (exit {proc.returncode}):\n"
                    f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}", pytrace=False)
    return out


def _built(built_fmus: Path, relative: str) -> Path:
    """The FMU the build wrote at built_fmus/relative; a clear failure if it wrote none."""
    path = built_fmus / relative
    if not path.is_file():
        found = sorted(str(p.relative_to(built_fmus)) for p in built_fmus.rglob("*.fmu"))
        pytest.fail(f"build_fmu.py wrote no {relative} (it wrote: {', '.join(found) or 'nothing'})",
                    pytrace=False)
    return path


@pytest.fixture(scope="session")
def crane_fmu(built_fmus) -> Path:
    """ElasticDualTrolleyCrane.fmu: the pythonfmu co-simulation FMU."""
    return _built(built_fmus, CRANE_FMU)


@pytest.fixture(scope="session")
def crane_md(crane_fmu):
    """fmpy's ModelDescription of crane_fmu."""
    return read_model_description(str(crane_fmu))


@pytest.fixture(scope="session")
def crane_unzipped(crane_fmu, tmp_path_factory) -> Path:
    """crane_fmu extracted once, for the tests that load it from a folder (read only)."""
    return extract(crane_fmu, tmp_path_factory.mktemp("crane_unzipped"))


@pytest.fixture(scope="session")
def controller_fmu(built_fmus) -> Path:
    """standalone/AntiSwayController.fmu: the anti-sway controller (C) behind FMI 2.0."""
    from crane_build.controller import FMI2_FILENAME

    return _built(built_fmus, FMI2_FILENAME)


@pytest.fixture(scope="session")
def controller_fmi3_fmu(built_fmus) -> Path:
    """standalone/AntiSwayController-fmi3.fmu: the anti-sway controller behind FMI 3.0."""
    from crane_build.controller import FMI3_FILENAME

    return _built(built_fmus, FMI3_FILENAME)


@pytest.fixture(scope="session")
def standalone_fmu(built_fmus) -> Path:
    """standalone/ElasticDualTrolleyCrane.fmu: the C core behind FMI 2.0, no Python."""
    from crane_build.standalone import FMI2_FILENAME

    return _built(built_fmus, FMI2_FILENAME)


@pytest.fixture(scope="session")
def fmi3_fmu(built_fmus) -> Path:
    """standalone/ElasticDualTrolleyCrane-fmi3.fmu: the C core behind FMI 3.0."""
    from crane_build.standalone import FMI3_FILENAME

    return _built(built_fmus, FMI3_FILENAME)


@pytest.fixture(scope="session")
def wine(tmp_path_factory):
    """Debian's wine64 with a prefix of its own, for the Windows binaries' tests; skips (or,
    under CI, fails) where wine is not installed (support.standalone.Wine)."""
    from support.standalone import Wine

    w = Wine(tmp_path_factory.mktemp("wineprefix"))
    yield w
    w.stop()


def pytest_collection_modifyitems(config, items):
    """Markers from what a test needs: the FMU build makes it slow (the build alone takes
    a minute or more), wine makes it a wine test. ``pytest -m "not slow"`` runs the rest in
    seconds."""
    for item in items:
        needs = set(getattr(item, "fixturenames", ()))
        if "wine" in needs:
            item.add_marker(pytest.mark.wine)
        if needs & {"built_fmus", "wine"}:
            item.add_marker(pytest.mark.slow)


_KEPT = []   # pythonfmu instances the tests never free (see below)


@pytest.fixture(autouse=True, scope="session")
def _never_free_pythonfmu_instances():
    """pythonfmu 0.7.0's own binary: once a call has failed (the slave raised, fmi2Fatal),
    fmi2FreeInstance of that instance leaves the process to crash at exit (SIGSEGV, after
    every test has passed; reproduced with a ten-line pythonfmu slave, README "Which FMU
    where"). The test process frees no pythonfmu instance: it keeps them to the end."""
    from fmpy.fmi2 import _FMU2

    free = _FMU2.freeInstance

    def keep_or_free(self):
        if (Path(self.unzipDirectory) / "resources" / "slavemodule.txt").is_file():
            _KEPT.append(self)
        else:
            free(self)

    _FMU2.freeInstance = keep_or_free
    yield
    _FMU2.freeInstance = free
