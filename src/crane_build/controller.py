"""The anti-sway controller as standalone FMUs: the C library ``fmu_src/control/`` behind the
project's FMI 2.0 and 3.0 layers, with no Python at run time.

- ``standalone/AntiSwayController.fmu``: FMI 2.0 co-simulation, ``binaries/linux64`` and
  ``binaries/win64``;
- ``standalone/AntiSwayController-fmi3.fmu``: FMI 3.0 co-simulation, ``binaries/x86_64-linux``
  and ``binaries/x86_64-windows``.

Built beside the crane's standalone FMUs, the same way (:mod:`crane_build.standalone`): the
crane's core (the design linearizes the crane through it) and the controller's sources, the
shared ``instance.c`` with the controller's ``fmu_model.h``, ``ctl_config.h`` generated
from ``crane.control.VARIABLES``, the modelDescription written from the same table (names
and value references as the earlier pythonfmu controller's).
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from crane import native_build, native_control
from crane.control import AXES, VARIABLES

from . import sources, standalone
from .description import checked

MODEL_IDENTIFIER = "AntiSwayController"
FMI2_FILENAME = f"standalone/{MODEL_IDENTIFIER}.fmu"
FMI3_FILENAME = f"standalone/{MODEL_IDENTIFIER}-fmi3.fmu"
DESCRIPTION = ("Anti-sway controller of the elastic dual-trolley crane: LQR state feedback or a "
               "ZVD-shaped trapezoid move to set-points, designed on the crane model's linearization")
# ``mode`` stays a plain Integer: libcosim does not know FMI enumeration variables (with one,
# an InitialValue for mode fails: "No such variable: controller:mode").
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "45.0", "stepSize": "0.01"}


def build(out_dir: Path) -> list[Path]:
    """Both standalone controller FMUs (FMI 2.0, FMI 3.0) into out_dir; their paths."""
    variables = checked(VARIABLES)
    with tempfile.TemporaryDirectory(prefix="build_controller_") as tmp:
        tmp = Path(tmp)
        native_control.write(tmp / "config", VARIABLES, AXES)
        core = standalone.Core((*native_build.CORE_SOURCES, *native_control.CONTROL_SOURCES),
                               native_build.CFLAGS_PORTABLE, native_build.CORE_DIR, tmp / "config",
                               model_dir=native_control.CONTROL_DIR, identifier=MODEL_IDENTIFIER)
        meta = sources.model_meta(MODEL_IDENTIFIER, DESCRIPTION)
        meta["generationTool"] = "build_fmu.py (zig cc)"
        return standalone.build(out_dir, variables, core, meta, DEFAULT_EXPERIMENT, tmp / "binaries")
