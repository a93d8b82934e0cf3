"""dist/AntiSwayController.fmu: the anti-sway controller as an FMI 2.0 co-simulation FMU.

Built next to the crane FMU, the same way (:func:`crane_build.pythonfmu.build_pythonfmu`):
pythonfmu from the slave ``fmu_src/slaves/AntiSwayController.py`` with the bundled model
package ``crane`` (the controller is designed on its linearization), the modelDescription
written from the table ``crane.control.VARIABLES`` (rows of ``crane.variables.Variable``)
by the project's generator
(``crane_build.description``: units, descriptions, exact starts, ranges, InitialUnknowns).
"""
from __future__ import annotations

from pathlib import Path

from crane.control import VARIABLES

from . import sources
from .description import checked
from .pythonfmu import build_pythonfmu, rewritten_description

MODEL_IDENTIFIER = "AntiSwayController"
SLAVE_FILE = sources.SLAVES_DIR / f"{MODEL_IDENTIFIER}.py"
FMU_FILENAME = f"{MODEL_IDENTIFIER}.fmu"
DESCRIPTION = ("Anti-sway controller of the elastic dual-trolley crane: LQR state feedback or a "
               "ZVD-shaped trapezoid move to set-points, designed on the crane model's linearization")
# ``mode`` stays a plain Integer: libcosim does not know FMI enumeration variables (with one,
# an InitialValue for mode fails: "No such variable: controller:mode").
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "45.0", "stepSize": "0.01"}


def build(out_dir: Path) -> Path:
    """Build the controller FMU into out_dir (see the module doc); returns its path."""
    variables = checked(VARIABLES)
    return build_pythonfmu(
        SLAVE_FILE, FMU_FILENAME, out_dir,
        lambda xml: rewritten_description(xml, variables, MODEL_IDENTIFIER, DESCRIPTION,
                                          DEFAULT_EXPERIMENT))
