"""pythonfmu slave of the FMU AntiSwayController: FMI variables <-> ``crane.control.Controller``.

Thin by design: the variables are the table ``crane.control.VARIABLES``; the controller is
designed (linearization, Riccati equations, shaper) in exitInitializationMode from the
parameters set before, and each doStep turns the inputs (the crane's outputs of the last
communication point, and the set-points) into the outputs (the crane's accelerations). The
design and the control law are ``crane.control``'s, on the model core bundled in the FMU
(``resources/crane``, loaded under a private module name). Errors are logged with status
error and raised: the project's FMU binary reports them as fmi2Error.
"""
from __future__ import annotations

import importlib.util
import math
import os
import sys
from pathlib import Path

import numpy as np

from pythonfmu import Fmi2Slave, Integer, Real
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability

_BUNDLED_NAME = "_AntiSwayController_crane"


def _bundled_crane():
    """The ``crane`` package next to this file, imported once per process under a private
    name (never compiling: the FMU carries the compiled kernel)."""
    if _BUNDLED_NAME in sys.modules:
        return sys.modules[_BUNDLED_NAME]
    package = Path(__file__).resolve().parent / "crane"
    spec = importlib.util.spec_from_file_location(
        _BUNDLED_NAME, package / "__init__.py", submodule_search_locations=[str(package)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[_BUNDLED_NAME] = module
    saved = os.environ.get("CRANE_NO_COMPILE")
    os.environ["CRANE_NO_COMPILE"] = "1"
    try:
        spec.loader.exec_module(module)
        importlib.import_module(_BUNDLED_NAME + ".control")
    except BaseException:
        for name in [n for n in sys.modules if n.split(".")[0] == _BUNDLED_NAME]:
            del sys.modules[name]
        raise
    finally:
        if saved is None:
            del os.environ["CRANE_NO_COMPILE"]
        else:
            os.environ["CRANE_NO_COMPILE"] = saved
    return module


crane = _bundled_crane()
control = crane.control
_VARIABLES = control.VARIABLES
_BY_VR = {v.vr: v for v in _VARIABLES}
_OUTPUTS = tuple(v for v in _VARIABLES if v.causality == "output")
if [v.vr for v in _VARIABLES] != list(range(len(_VARIABLES))):
    raise ImportError("crane.control.VARIABLES: value references must be 0..n-1 in table order")


class FmuError(RuntimeError):
    """A failure reported to the importer (the message says what and why)."""


_INPUTS = [v.vr for v in _VARIABLES if v.causality == "input"]
_OUTPUT_VRS = [v.vr for v in _OUTPUTS]
# inputs and outputs each occupy a contiguous range of value references: slices of the buffer
_IN0, _IN1, _OUT0, _OUT1 = _INPUTS[0], _INPUTS[-1] + 1, _OUTPUT_VRS[0], _OUTPUT_VRS[-1] + 1
if _INPUTS != list(range(_IN0, _IN1)) or _OUTPUT_VRS != list(range(_OUT0, _OUT1)):
    raise ImportError("crane.control.VARIABLES: inputs and outputs must each be contiguous")
_INTEGER = {v.vr for v in _VARIABLES if v.kind == "Integer"}
_NAMES = [v.name for v in _VARIABLES]


class AntiSwayController(Fmi2Slave):
    """Anti-sway controller of the elastic dual-trolley crane (LQR, ZVD), FMI 2.0 co-simulation."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # every variable's value by value reference
        self._values = np.array([0.0 if v.start is None else float(v.start) for v in _VARIABLES])
        self._controller = None
        self._h = None
        self._initialized = False
        for v in _VARIABLES:  # pythonfmu numbers them in this order: their value references
            self._register(v)

    def _register(self, v):
        vr = v.vr
        if v.kind == "Integer":
            getter = lambda: int(self._values[vr])
        else:
            getter = lambda: float(self._values[vr])
        if v.causality == "output":
            self.register_variable(Real(v.name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        initial=Fmi2Initial.calculated, getter=getter,
                                        description=v.description), nested=False)
            return
        setter = lambda value: self._set(vr, value)
        if v.causality == "input":
            var = Real(v.name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                       start=v.start, getter=getter, setter=setter, description=v.description)
        else:
            cls = Integer if v.kind == "Integer" else Real
            var = cls(v.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                      initial=Fmi2Initial.exact, start=v.start, getter=getter, setter=setter,
                      description=v.description)
        self.register_variable(var, nested=False)

    def _fail(self, message: str):
        self.log(message, Fmi2Status.error)
        raise FmuError(message) from None

    def _set(self, vr, value):
        v = _BY_VR[vr]
        if v.causality == "parameter" and self._initialized:
            self._fail(f"parameter {v.name} is fixed: it can be set only before fmi2ExitInitializationMode")
        self._values[vr] = value

    def _named(self) -> dict:
        return {name: (int(x) if vr in _INTEGER else float(x))
                for vr, (name, x) in enumerate(zip(_NAMES, self._values.tolist()))}

    def exit_initialization_mode(self):
        named = self._named()
        try:
            controller = control.from_parameters(named)
        except (control.DesignError, crane.ParameterError) as e:
            self._fail(f"initialization failed: {e}")
        except Exception as e:
            self._fail(f"initialization failed: the controller could not be designed: {type(e).__name__}: {e}")
        self._controller = controller.bind(_NAMES, [v.name for v in _OUTPUTS])
        self._h = named["sampleTime"]
        self._initialized = True

    def do_step(self, current_time, step_size):
        # the usual call passes one comparison; anything else goes through _check_step
        if step_size != self._h and self._check_step(step_size):
            return True
        values = self._values
        if not math.isfinite(sum(values[_IN0:_IN1].tolist())):   # inf or nan if any input is
            bad = next(vr for vr in _INPUTS if not math.isfinite(values[vr]))
            self._fail(f"fmi2DoStep at t = {current_time!r} s: input {_NAMES[bad]} = {values[bad]} is not finite")
        values[_OUT0:_OUT1] = self._controller(values)
        return True

    def _check_step(self, step_size) -> bool:
        if self._controller is None:
            self._fail("fmi2DoStep called before fmi2ExitInitializationMode")
        if not math.isclose(step_size, self._h, rel_tol=1e-9, abs_tol=0.0):
            self._fail(f"fmi2DoStep: communication step {step_size!r} s differs from the sample "
                       f"time the controller is designed for, sampleTime = {self._h!r} s")
        return False
