"""Elastic dual-trolley overhead crane (Yao et al. 2021): the model, a client of its C core.

Parameters (SI) -> prepared equations -> CraneModel (state in time) -> outputs; the physics
and numerics are the C core's (``fmu_src/core/crane.h``), shared with the standalone FMUs.
"""
from .drives import drive_range, drive_states
from .model import CraneModel, Equations, InputError, RangeWarning, SolverError
from .outputs import INPUTS, OUTPUTS, OUTPUT_NAMES
from .parameters import PARAMETERS, ParameterError, Parameters
from .simulate import simulate

__all__ = ["CraneModel", "Equations", "InputError", "Linearization", "SolverError", "INPUTS",
           "OUTPUTS", "OUTPUT_NAMES", "PARAMETERS", "ParameterError", "Parameters", "RangeWarning",
           "drive_range", "drive_states", "linearize", "simulate"]


def __getattr__(name):
    # the linearization needs scipy; the model, and so the crane FMU, needs only numpy
    if name in ("linearize", "Linearization"):
        import importlib
        return getattr(importlib.import_module(".linearization", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
