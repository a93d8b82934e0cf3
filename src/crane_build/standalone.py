"""The standalone FMUs: the crane's C core behind FMI functions, with no Python at run time.

- ``standalone/ElasticDualTrolleyCrane.fmu``: FMI 2.0 co-simulation,
  ``binaries/linux64/*.so`` and ``binaries/win64/*.dll``;
- ``standalone/ElasticDualTrolleyCrane-fmi3.fmu``: FMI 3.0 co-simulation,
  ``binaries/x86_64-linux/*.so`` and ``binaries/x86_64-windows/*.dll``.

Each binary is the core's C sources (``crane.native_build.CORE_SOURCES``, with the generated
``crane_config.h``) and the FMI layer of its version (``fmu_src/fmi/``:
``fmi2Functions.c`` or ``fmi3Functions.c`` over the shared ``instance.c``, the plumbing of
every model, with the model's own ``fmu_model.h``: the crane's in ``fmu_src/fmi/crane/``;
another model, e.g. the anti-sway controller (:mod:`crane_build.controller`), is a ``Core``
of its own sources and ``fmu_model.h``), compiled with
zig for Linux (glibc 2.17) and Windows (:mod:`crane.toolchain`). The official FMI
headers come from the installed fmpy (its ``c-code/`` folder). The modelDescription is
written by :mod:`crane_build.description` from the same tables as the pythonfmu FMU's, with
the same names and value references. The guid (FMI 2) and instantiationToken (FMI 3) are
a hash of the modelDescription and the sources, so the same sources always give the same
FMU and the binary refuses a modelDescription of another build.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import crane
from crane import native_build, native_config, toolchain

from . import description, sources
from .pythonfmu import DEFAULT_EXPERIMENT, DESCRIPTION

LAYER_DIR = sources.FMI_DIR
MODEL_IDENTIFIER = "ElasticDualTrolleyCrane"
FMI2_FILENAME = f"standalone/{MODEL_IDENTIFIER}.fmu"
FMI3_FILENAME = f"standalone/{MODEL_IDENTIFIER}-fmi3.fmu"

# The log categories of instance.c (instance_categories), which fmi2SetDebugLogging and
# fmi3SetDebugLogging accept.
LOG_CATEGORIES = (
    ("logStatusWarning", "Warnings: the model is outside the range it is verified for"),
    ("logStatusError", "Errors: a call failed (the message names the variable and what to change)"),
    ("logAll", "Everything, also what the FMU did (initialization, reset)"),
)

FMI2_COSIMULATION = {   # and the modelIdentifier, first
    "needsExecutionTool": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "maxOutputDerivativeOrder": "0",
    "canRunAsynchronuously": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}
FMI3_COSIMULATION = {
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "providesDirectionalDerivatives": "false",
    "providesAdjointDerivatives": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "maxOutputDerivativeOrder": "0",
    "providesIntermediateUpdate": "false",
    "mightReturnEarlyFromDoStep": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false",
    "hasEventMode": "false",
}


class StandaloneBuildError(RuntimeError):
    """A standalone FMU could not be built or is not valid."""


@dataclass(frozen=True)
class Core:
    """What the binaries are compiled from: the model's sources and flags, the folder of
    crane.h, the folder holding the generated headers (crane_config.h, ...), the folder of
    the model's fmu_model.h, and the FMUs' model identifier."""

    sources: tuple[Path, ...]
    cflags: tuple[str, ...]
    include_dir: Path
    config_dir: Path
    model_dir: Path = LAYER_DIR / "crane"
    identifier: str = MODEL_IDENTIFIER

    @property
    def includes(self) -> list[Path]:
        return [self.config_dir, self.model_dir, self.include_dir, LAYER_DIR]

    def filename(self, version: "Version") -> str:
        return f"standalone/{self.identifier}{'' if version.fmi == 2 else '-fmi3'}.fmu"

    def headers(self) -> list[Path]:
        return [p for folder in self.includes for p in sorted(Path(folder).glob("*.h"))]


@dataclass(frozen=True)
class Version:
    fmi: int
    filename: str
    layer: str            # the FMI layer's C file in LAYER_DIR
    token_define: str     # the C macro the layer checks the guid / token against


FMI2 = Version(2, FMI2_FILENAME, "fmi2Functions.c", "CRANE_FMU_GUID")
FMI3 = Version(3, FMI3_FILENAME, "fmi3Functions.c", "CRANE_FMU_TOKEN")


def fmi_headers() -> Path:
    """The folder of the official FMI 2.0 and 3.0 headers shipped with fmpy."""
    try:
        import fmpy
    except ImportError:
        raise StandaloneBuildError("the FMI headers come from fmpy's c-code/ folder: install fmpy") from None
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    for header in ("fmi2Functions.h", "fmi3Functions.h"):
        if not (folder / header).is_file():
            raise StandaloneBuildError(f"fmpy {fmpy.__version__} has no {folder / header}")
    return folder


def layer_sources(version: Version) -> list[Path]:
    return [LAYER_DIR / "instance.c", LAYER_DIR / version.layer]


def _model_description(version: Version, variables, token: str, meta, default_experiment,
                       identifier: str = MODEL_IDENTIFIER) -> bytes:
    common = dict(meta=meta, log_categories=LOG_CATEGORIES, default_experiment=default_experiment)
    if version.fmi == 2:
        return description.fmi2(variables, guid=token, cosimulation={"modelIdentifier": identifier,
                                                                     **FMI2_COSIMULATION}, **common)
    return description.fmi3(variables, instantiation_token=token,
                            cosimulation={"modelIdentifier": identifier, **FMI3_COSIMULATION}, **common)


def _token(version: Version, variables, core: Core, meta, default_experiment) -> str:
    """A hash of the modelDescription (without its token) and of every source file."""
    h = hashlib.sha256(_model_description(version, variables, "", meta, default_experiment,
                                          core.identifier))
    for path in [*core.sources, *layer_sources(version), *core.headers()]:
        h.update(Path(path).name.encode() + b"\0" + Path(path).read_bytes())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


def _zip(path: Path, members: dict[str, bytes]) -> None:
    """Write the FMU; fixed timestamps, so that the same sources give the same file."""
    partial = path.with_name(f".{path.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            z.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
    os.replace(partial, path)   # readers never see a half-written FMU


def _validate(path: Path) -> None:
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(path))
    if problems:
        raise StandaloneBuildError(f"{path} is not valid:\n" + "\n".join(f"  {p}" for p in problems))


def _core_objects(target: toolchain.Target, core: Core, scratch: Path) -> list[Path]:
    """The core and the shared instance.c compiled for target (once for both FMI versions)."""
    try:
        return toolchain.compile_objects(target, [*core.sources, LAYER_DIR / "instance.c"],
                                         core.includes, {},
                                         scratch / target.name / "core", core.cflags)
    except toolchain.ToolchainError as e:
        raise StandaloneBuildError(str(e)) from None


def build_version(version: Version, out_dir: Path, variables, core: Core, meta: dict[str, str],
                  default_experiment: dict[str, str], scratch: Path, core_objects) -> Path:
    """Build one standalone FMU into out_dir (its filename under it); return its path.
    core_objects: target name -> the target's _core_objects."""
    token = _token(version, variables, core, meta, default_experiment)
    members = {"modelDescription.xml": _model_description(version, variables, token, meta,
                                                          default_experiment, core.identifier)}
    includes = [*core.includes, fmi_headers()]
    defines = {version.token_define: f'"{token}"'}
    if version.fmi == 3:
        defines["CRANE_FMU_TIME_VR"] = str(description.FMI3_TIME_VR)
    for target in toolchain.TARGETS:
        platform = target.fmi2_platform if version.fmi == 2 else target.fmi3_platform
        folder = scratch / target.name / f"fmi{version.fmi}"
        library = folder / f"{core.identifier}{target.suffix}"
        try:
            layer = toolchain.compile_objects(target, [LAYER_DIR / version.layer], includes, defines,
                                              folder, core.cflags)
            toolchain.link_shared(target, [*core_objects[target.name], *layer], library)
        except toolchain.ToolchainError as e:
            raise StandaloneBuildError(str(e)) from None
        members[f"binaries/{platform}/{library.name}"] = library.read_bytes()
    path = Path(out_dir) / core.filename(version)
    path.parent.mkdir(parents=True, exist_ok=True)
    _zip(path, members)
    _validate(path)
    return path


def build(out_dir: Path, variables, core: Core, meta: dict[str, str],
          default_experiment: dict[str, str], scratch: Path) -> list[Path]:
    """Both standalone FMUs (FMI 2.0, FMI 3.0) into out_dir; their paths."""
    core_objects = {t.name: _core_objects(t, core, scratch) for t in toolchain.TARGETS}
    return [build_version(v, out_dir, variables, core, meta, default_experiment, scratch, core_objects)
            for v in (FMI2, FMI3)]


def build_crane(out_dir: Path) -> list[Path]:
    """The crane's standalone FMUs (FMI 2.0 and 3.0, Linux and Windows binaries) into
    ``out_dir/standalone/``: the C core with the generated crane_config.h behind the FMI
    layers of ``fmu_src/fmi``."""
    with tempfile.TemporaryDirectory(prefix="build_standalone_") as tmp:
        tmp = Path(tmp)
        native_config.write(tmp / "config")
        core = Core(native_build.CORE_SOURCES, native_build.CFLAGS_PORTABLE,
                    native_build.CORE_DIR, tmp / "config")
        meta = sources.model_meta(MODEL_IDENTIFIER, DESCRIPTION)
        meta["generationTool"] = "build_fmu.py (zig cc)"
        return build(out_dir, description.crane_variables(crane), core, meta,
                     DEFAULT_EXPERIMENT, tmp / "binaries")
