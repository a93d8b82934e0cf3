"""The pythonfmu FMUs: a slave of ``fmu_src/slaves`` with the ``crane`` package bundled.

The FMU is pythonfmu's (its builder, its binary): the slave file, and the model package
``crane`` with its C core's sources and the core library compiled from them
(``resources/crane``). pythonfmu's ``modelDescription.xml`` is then rewritten by
:mod:`crane_build.description` from the variable tables (units, display units, exact
starts, ranges, ModelStructure), never from a copy here, and the result is checked with
``fmpy.validate_fmu``.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import crane
from crane import native_build

from . import description, sources

MODEL_IDENTIFIER = "ElasticDualTrolleyCrane"
SLAVE_FILE = sources.SLAVES_DIR / f"{MODEL_IDENTIFIER}.py"
FMU_FILENAME = f"{MODEL_IDENTIFIER}.fmu"
DESCRIPTION = ("Elastic dual-trolley overhead crane (Yao et al. 2021): flexible girder, elastic "
               "ropes and a rigid cargo hanging from two trolleys, driven by the girder's and "
               "the trolleys' accelerations")
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "60.0", "stepSize": "0.01"}


class BuildError(RuntimeError):
    """An FMU could not be built, or what was built is not a valid FMU."""


def rewritten_description(xml_bytes: bytes, variables, model_name: str, description_text: str,
                          default_experiment: dict[str, str]) -> bytes:
    """pythonfmu's modelDescription.xml rewritten from the tables by the project's generator;
    kept from pythonfmu's: the guid, the ``<CoSimulation>`` capabilities, the log categories
    and the generation date. Its variables must be the tables' (names, value references,
    causalities), or the slave and the declaration disagree."""
    root = ET.fromstring(xml_bytes)
    registered = [(sv.get("name"), int(sv.get("valueReference")), sv.get("causality"))
                  for sv in root.find("ModelVariables").findall("ScalarVariable")]
    declared = [(v.name, v.vr, v.causality) for v in variables]
    if registered != declared:
        diff = sorted(set(registered) ^ set(declared)) or "their order"
        raise BuildError(f"the slave {model_name}'s variables differ from the tables: {diff}")
    meta = sources.model_meta(model_name, description_text)
    meta["generationTool"] = f"{root.get('generationTool', 'PythonFMU')} + build_fmu.py"
    if root.get("generationDateAndTime"):
        meta["generationDateAndTime"] = root.get("generationDateAndTime")
    logged = root.find("LogCategories")
    categories = [(c.get("name"), c.get("description", "")) for c in ([] if logged is None else logged)]
    return description.fmi2(variables, guid=root.get("guid"), meta=meta,
                            cosimulation=dict(root.find("CoSimulation").attrib),
                            log_categories=categories, default_experiment=default_experiment)


def _stage_crane(stage: Path) -> None:
    """The model package as the FMU carries it: its modules, its core's sources in
    ``crane/core`` and the core library compiled from them (so the FMU never compiles)."""
    library = native_build.find() or native_build.build()
    target = stage / "crane"
    target.mkdir()
    for path in sources.package_files(sources.CRANE_DIR):
        relative = path.relative_to(sources.CRANE_DIR)
        if relative.parts[0] == "core":      # an installed copy holds the core here too
            continue
        (target / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target / relative)
    (target / "core").mkdir()
    for path in sources.package_files(sources.CORE_DIR):
        shutil.copy2(path, target / "core" / path.name)
    shutil.copy2(library, target / "core" / library.name)


def _validate(fmu_path: Path) -> None:
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(fmu_path))
    if problems:
        raise BuildError(f"{fmu_path} is not valid:\n" + "\n".join(f"  {p}" for p in problems))


def build_pythonfmu(slave_file: Path, filename: str, out_dir: Path, describe,
                    **capabilities) -> Path:
    """A pythonfmu FMU of ``slave_file`` with the ``crane`` package bundled, pythonfmu's
    modelDescription replaced by ``describe(xml)``, validated, written atomically to
    ``out_dir/filename``; returns its path. Must run in a process of its own (see
    :func:`crane_build.cli.build`)."""
    from pythonfmu.builder import FmuBuilder
    from pythonfmu.osutil import get_platform

    if not slave_file.is_file():
        raise BuildError(f"slave not found: {slave_file}")
    platform = get_platform()
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="build_fmu_") as tmp:
        tmp = Path(tmp)
        stage = tmp / "stage"
        stage.mkdir()
        shutil.copy2(slave_file, stage / slave_file.name)
        _stage_crane(stage)
        raw = FmuBuilder.build_FMU(stage / slave_file.name, dest=tmp / "raw",
                                   project_files=[stage / "crane"], **capabilities)
        built = tmp / filename
        with zipfile.ZipFile(raw) as src, zipfile.ZipFile(built, "w", zipfile.ZIP_DEFLATED) as dst:
            for info in src.infolist():
                if info.filename.startswith("binaries/") and not info.filename.startswith(f"binaries/{platform}/"):
                    continue  # the bundled core is compiled for this platform only
                data = src.read(info.filename)
                if info.filename == "modelDescription.xml":
                    data = describe(data)
                dst.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
        _validate(built)
        partial = out_dir / f".{filename}.partial"
        shutil.copyfile(built, partial)
        os.replace(partial, out_dir / filename)  # readers never see a half-written FMU
    return out_dir / filename


def build_crane(out_dir: Path) -> Path:
    """``ElasticDualTrolleyCrane.fmu``, the crane's pythonfmu FMU, into out_dir."""
    variables = description.crane_variables(crane)
    return build_pythonfmu(
        SLAVE_FILE, FMU_FILENAME, out_dir,
        lambda xml: rewritten_description(xml, variables, MODEL_IDENTIFIER, DESCRIPTION,
                                          DEFAULT_EXPERIMENT),
        canGetAndSetFMUstate=True, canSerializeFMUstate=True,
        canHandleVariableCommunicationStepSize=True)
