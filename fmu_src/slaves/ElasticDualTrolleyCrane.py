"""pythonfmu slave of the FMU ElasticDualTrolleyCrane: FMI variables <-> ``crane.CraneModel``.

Thin by design: it registers the FMI variables from the tables of the model package
(``PARAMETERS``, ``INPUTS``, ``OUTPUTS``), builds the model in exitInitializationMode (so
parameters set before take effect), advances it in doStep and copies its outputs. Physics,
validation and integration are the model's. The values live in one float64 buffer by value
reference, which get_real and set_real serve.

The model package is the copy bundled in the FMU (``resources/crane``), loaded under a private
module name, so the FMU runs its own model even in a process that imports another ``crane``.

Errors (invalid parameter, non-finite input, diverging solution, misuse) are logged with
status error and raised: pythonfmu's binary turns the exception into fmi2Fatal (README,
"Which FMU where"). On failure the model and the outputs keep their last valid values.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
from pythonfmu import Boolean, Fmi2Slave, Integer, Real
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability

_BUNDLED_NAME = "_ElasticDualTrolleyCrane_crane"


def _bundled_crane():
    """The ``crane`` package next to this file, imported once per process under a private name."""
    module = sys.modules.get(_BUNDLED_NAME)
    if module is not None:
        return module
    package = Path(__file__).resolve().parent / "crane"
    spec = importlib.util.spec_from_file_location(
        _BUNDLED_NAME, package / "__init__.py", submodule_search_locations=[str(package)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[_BUNDLED_NAME] = module
    # The FMU carries the compiled kernel; the package must load it, never run a compiler.
    no_compile = os.environ.get("CRANE_NO_COMPILE")
    os.environ["CRANE_NO_COMPILE"] = "1"
    try:
        spec.loader.exec_module(module)
    except BaseException:
        for name in [n for n in sys.modules if n == _BUNDLED_NAME or n.startswith(_BUNDLED_NAME + ".")]:
            del sys.modules[name]
        raise
    finally:
        if no_compile is None:
            del os.environ["CRANE_NO_COMPILE"]
        else:
            os.environ["CRANE_NO_COMPILE"] = no_compile
    return module


crane = _bundled_crane()
_PARAMETERS = crane.parameters.PARAMETERS
_INPUTS = crane.outputs.INPUTS
_OUTPUTS = crane.outputs.OUTPUTS

_PARAMETER_NAMES = tuple(s.name for s in _PARAMETERS)
_PARAMETER_VRS = tuple(s.vr for s in _PARAMETERS)
# Value references are the tables' (fixed once published). Inputs and outputs each occupy a
# contiguous range, so the value buffer has views on them.
_N_PAR, _N_IN, _N_OUT = len(_PARAMETERS), len(_INPUTS), len(_OUTPUTS)
_IN0, _OUT0 = _INPUTS[0].vr, _OUTPUTS[0].vr
_KIND = {s.vr: (s.name, s.kind) for s in _PARAMETERS}
_KIND.update({o.vr: (o.name, "Real") for o in (*_INPUTS, *_OUTPUTS)})
_N_VARS = len(_KIND)
if sorted(_KIND) != list(range(_N_VARS)) or [o.vr for o in _INPUTS] != list(range(_IN0, _IN0 + _N_IN)) \
        or [o.vr for o in _OUTPUTS] != list(range(_OUT0, _OUT0 + _N_OUT)):
    raise ImportError("crane's tables: value references must be 0..n-1, inputs and outputs each contiguous")
_VAR_NAMES = tuple(_KIND[vr][0] for vr in range(_N_VARS))
_TYPES = tuple(_KIND[vr][1] for vr in range(_N_VARS))
_VRS_OF_TYPE = {kind: frozenset(vr for vr, t in enumerate(_TYPES) if t == kind)
                for kind in ("Real", "Integer", "Boolean", "String")}
_INPUT_VRS = frozenset(range(_IN0, _IN0 + _N_IN))
_OUTPUT_VRS = frozenset(range(_OUT0, _OUT0 + _N_OUT))
_PY_TYPE = {"Real": float, "Integer": int, "Boolean": bool}
_AS_TYPE = tuple(_PY_TYPE[t] for t in _TYPES)  # a stored (float) value as its variable's type

_STATE_MAGIC = b"ElasticDualTrolleyCrane FMU state\n"
# Format 2 ends with the CRC-32 (zlib's) of every byte before it: a corrupt state is refused
# instead of running on with flipped bits in the parameters or the integrator's data.
_STATE_VERSION = 2
_STATE_KEYS = frozenset({"mode", "t0", "tolerance", "model_tolerance", "values", "model_parameters",
                         "model"})
_LAYOUT = zlib.crc32("\n".join(f"{n}:{t}" for n, t in zip(_VAR_NAMES, _TYPES)).encode())

_INSTANTIATED, _INITIALIZATION, _STEP, _TERMINATED = "instantiated", "initialization", "step", "terminated"


def _fmi_variable(vr: int):
    """pythonfmu's declaration of the variable with value reference vr (get_real and friends
    below serve the values, so no getter or setter is attached)."""
    for s in _PARAMETERS:
        if s.vr == vr:
            cls = {"Real": Real, "Integer": Integer, "Boolean": Boolean}[s.kind]
            return cls(s.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                       initial=Fmi2Initial.exact, description=s.description)
    for o in _INPUTS:
        if o.vr == vr:
            return Real(o.name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                        start=0.0, description=o.description)
    o = next(o for o in _OUTPUTS if o.vr == vr)
    return Real(o.name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                initial=Fmi2Initial.calculated, description=o.description)


class FmuError(RuntimeError):
    """A failure reported to the importer (the message says what and why)."""


class ElasticDualTrolleyCrane(Fmi2Slave):
    """Elastic dual-trolley overhead crane, FMI 2.0 co-simulation."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # Current value of every variable, by value reference, as float64 (Integer and Boolean
        # parameters as whole numbers, _AS_TYPE restores their type); changed in place, as the
        # views on inputs and outputs below require.
        self._values = np.zeros(_N_VARS)
        self._values[list(_PARAMETER_VRS)] = [float(s.start) for s in _PARAMETERS]
        self._inputs = self._values[_IN0:_IN0 + _N_IN]       # views
        self._outputs = self._values[_OUT0:_OUT0 + _N_OUT]
        self._mode = _INSTANTIATED
        self._t0 = 0.0
        self._tolerance = None         # the importer's relative tolerance, None: the core's
        self._model = None
        self._model_parameters = None  # the parameter values self._model was built with
        self._model_tolerance = None   # and the tolerance
        # pythonfmu numbers variables in the order they are registered: register by value reference
        for vr in range(_N_VARS):
            self.register_variable(_fmi_variable(vr), nested=False)

    def _set_mode(self, mode: str) -> None:
        self._mode = mode

    # ----------------------------------------------------------------- errors and logging

    def _fail(self, message: str):
        self.log(message, Fmi2Status.error)
        raise FmuError(message) from None

    # ----------------------------------------------------------------- variables

    def _check_vr(self, vr: int, kind: str) -> None:
        if not 0 <= vr < _N_VARS:
            self._fail(f"no variable has value reference {vr}")
        if _TYPES[vr] != kind:
            self._fail(f"variable {_VAR_NAMES[vr]} (value reference {vr}) is {_TYPES[vr]}, not {kind}")

    def _converted(self, vr: int, value):
        """value as variable vr stores it, if vr may be set now (else the call fails)."""
        if vr in _OUTPUT_VRS:
            self._fail(f"{_VAR_NAMES[vr]} is an output and cannot be set")
        if vr not in _INPUT_VRS:
            if self._mode not in (_INSTANTIATED, _INITIALIZATION):
                self._fail(f"parameter {_VAR_NAMES[vr]} is fixed: it can be set only before "
                           f"fmi2ExitInitializationMode (tried {value!r})")
            kind = _TYPES[vr]
            value = float(value) if kind == "Real" else int(value) if kind == "Integer" else bool(value)
        else:
            value = float(value)
        return value

    def _get(self, vrs, kind: str) -> list:
        if self._mode in (_INSTANTIATED, _INITIALIZATION) and not _OUTPUT_VRS.isdisjoint(vrs):
            if self._mode == _INSTANTIATED:
                name = next(_VAR_NAMES[vr] for vr in vrs if vr in _OUTPUT_VRS)
                self._fail(f"output {name} has no value before fmi2EnterInitializationMode "
                           f"(the outputs are computed from the parameters there)")
            self._build_model()  # initial unknowns are readable in initialization mode
        if not _VRS_OF_TYPE[kind].issuperset(vrs):
            for vr in vrs:
                self._check_vr(vr, kind)
        values, as_type = self._values, _PY_TYPE[kind]
        return [as_type(values[vr]) for vr in vrs]

    def _put(self, vrs, new_values, kind: str) -> None:
        """All or nothing: every value reference is checked before any value is stored."""
        checked = []
        for vr, value in zip(vrs, new_values):
            self._check_vr(vr, kind)
            checked.append((vr, self._converted(vr, value)))
        for vr, value in checked:
            self._values[vr] = value

    def get_real(self, vrs):
        return self._get(vrs, "Real")

    def get_integer(self, vrs):
        return self._get(vrs, "Integer")

    def get_boolean(self, vrs):
        return self._get(vrs, "Boolean")

    def get_string(self, vrs):
        for vr in vrs:
            self._check_vr(vr, "String")
        return []

    def set_real(self, vrs, values):
        # the per-step call: inputs in step mode, stored without further checks
        if self._mode == _STEP and _INPUT_VRS.issuperset(vrs):
            stored = self._values
            for vr, value in zip(vrs, values):
                stored[vr] = float(value)
            return
        self._put(vrs, values, "Real")

    def set_integer(self, vrs, values):
        self._put(vrs, values, "Integer")

    def set_boolean(self, vrs, values):
        self._put(vrs, values, "Boolean")

    def set_string(self, vrs, values):
        for vr in vrs:
            self._check_vr(vr, "String")

    # ----------------------------------------------------------------- model

    def _parameter_values(self) -> tuple:
        typed = self._typed_values()
        return tuple(typed[vr] for vr in _PARAMETER_VRS)

    def _typed_values(self) -> list:
        """Every variable's value as its type (float, int, bool), by value reference."""
        return [as_type(v) for as_type, v in zip(_AS_TYPE, self._values.tolist())]

    def _new_model(self, parameter_values: tuple, t0: float, tolerance):
        try:
            params = crane.Parameters.from_fmi(dict(zip(_PARAMETER_NAMES, parameter_values)))
            model = crane.CraneModel(params, t0=t0, warn=False)
            if tolerance is not None:   # checked, and any clamping logged, at setup
                self.log(model.equations.set_relative_tolerance(tolerance)[0] + " (the importer's tolerance)")
            return model
        except crane.ParameterError as e:
            self._fail(f"initialization failed: {e}")
        except crane.SolverError as e:
            self._fail(f"initialization failed: the initial state could not be computed: {e}")
        except Exception as e:
            self._fail(f"initialization failed: {type(e).__name__}: {e}")

    def _build_model(self) -> None:
        """Build the model from the current parameters (once; again only if they changed)."""
        parameters = self._parameter_values()
        if self._model is not None and self._model_parameters == parameters \
                and self._model_tolerance == self._tolerance:
            return
        model = self._new_model(parameters, self._t0, self._tolerance)
        try:
            outputs = model.outputs()
        except crane.SolverError as e:
            self._fail(f"initialization failed: {e}")
        if not all(math.isfinite(x) for x in outputs):
            bad = [o.name for o, x in zip(_OUTPUTS, outputs) if not math.isfinite(x)]
            self._fail(f"initialization failed: non-finite initial outputs {', '.join(bad)}")
        self._model, self._model_parameters = model, parameters
        self._model_tolerance = self._tolerance
        self._outputs[:] = outputs
        self._log_warnings(0)

    def _log_warnings(self, seen: int) -> None:
        """Log the model's range warnings after the first seen (docs/model.md, "Range of validity")
        with status fmi2Warning."""
        for text in self._model.warnings[seen:]:
            self.log(text, Fmi2Status.warning)

    # ----------------------------------------------------------------- FMI life cycle

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if not math.isfinite(start_time):
            self._fail(f"start time {start_time!r} is not finite")
        if tolerance is not None:   # toleranceDefined: the core's rule (crane_set_relative_tolerance)
            try:
                text, clamped = crane.model.relative_tolerance(tolerance)
            except ValueError as e:
                self._fail(f"fmi2SetupExperiment: {e}")
            if clamped:
                self.log(f"fmi2SetupExperiment: {text}", Fmi2Status.warning)
        self._t0 = float(start_time)
        self._tolerance = None if tolerance is None else float(tolerance)

    def enter_initialization_mode(self):
        self._set_mode(_INITIALIZATION)
        self._unshadow_host_modules()

    def _unshadow_host_modules(self) -> None:
        """pythonfmu's binary puts this FMU's resources folder first on the host's sys.path
        (once per instance); left there, its ``crane`` and ``pythonfmu`` would shadow the
        host's own packages, from a folder the importer may delete. The slave needs it only
        to be imported, so it leaves once the instance exists (not in __init__: pythonfmu's
        builder removes the folder itself after instantiating)."""
        if self.resources:
            here = os.path.normcase(os.path.abspath(self.resources))
            sys.path[:] = [p for p in sys.path if not p or os.path.normcase(os.path.abspath(p)) != here]

    def exit_initialization_mode(self):
        self._build_model()
        self._set_mode(_STEP)

    def do_step(self, current_time, step_size):
        model = self._model
        # Per step, one test passes the usual call (step mode, a finite step > 0 from exactly
        # the model's time); any other goes through _check_step, which says what is wrong.
        if not (self._mode == _STEP and 0.0 < step_size < math.inf and current_time == model.t):
            if self._check_step(current_time, step_size):
                return True
        seen = len(model.warnings)
        try:  # a failed step leaves the model (and so the outputs) as they were
            model.advance(current_time + step_size, self._inputs.tolist())
        except crane.InputError as e:
            self._fail(f"fmi2DoStep from t = {current_time!r} s failed: invalid input: {e}")
        except Exception as e:
            reason = str(e) if isinstance(e, crane.SolverError) else f"{type(e).__name__}: {e}"
            self._fail(f"fmi2DoStep from t = {current_time!r} s failed: {reason}")
        model.outputs_into(self._outputs)
        if len(model.warnings) != seen:
            self._log_warnings(seen)
        return True

    def _check_step(self, current_time, step_size) -> bool:
        """Raise if fmi2DoStep(current_time, step_size) is wrong now; True for a step of 0."""
        if self._mode != _STEP:
            self._fail(f"fmi2DoStep called in {self._mode} mode; call it after fmi2ExitInitializationMode")
        if not (step_size >= 0.0 and math.isfinite(step_size)):
            self._fail(f"fmi2DoStep: invalid communication step size {step_size!r} s")
        t = self._model.t
        if abs(current_time - t) > 1e-9 * max(1.0, abs(t)):
            self._fail(f"fmi2DoStep at t = {current_time!r} s, but the FMU is at t = {t!r} s")
        return step_size == 0.0

    def terminate(self):
        self._set_mode(_TERMINATED)

    # ----------------------------------------------------------------- FMU state

    def _get_fmu_state(self):
        return {
            "mode": self._mode,
            "t0": self._t0,
            "tolerance": self._tolerance,
            "model_tolerance": self._model_tolerance,
            "values": self._typed_values(),
            "model_parameters": None if self._model is None else list(self._model_parameters),
            "model": None if self._model is None else self._model.get_state(),
        }

    def _set_fmu_state(self, state):
        if not isinstance(state, dict) or set(state) != _STATE_KEYS:
            self._fail("fmi2SetFMUstate: not a state of this FMU")
        try:
            values = np.array(state["values"], dtype=float)
        except (TypeError, ValueError):
            values = None
        if values is None or values.shape != (_N_VARS,):
            self._fail("fmi2SetFMUstate: not a state of this FMU (variables differ)")
        model = None
        if state["model"] is not None:
            parameters = tuple(state["model_parameters"])
            if self._model is not None and self._model_parameters == parameters \
                    and self._model_tolerance == state["model_tolerance"]:
                model = self._model  # same parameters: reuse the prepared equations
            else:
                model = self._new_model(parameters, state["t0"], state["model_tolerance"])
            try:
                model.set_state(state["model"])
            except (ValueError, RuntimeError) as e:
                self._fail(f"fmi2SetFMUstate: the model rejected the state: {e}")
        self._t0 = state["t0"]
        self._tolerance = state["tolerance"]
        self._values[:] = values
        self._model = model
        self._model_parameters = None if model is None else tuple(state["model_parameters"])
        self._model_tolerance = None if model is None else state["model_tolerance"]
        self._set_mode(state["mode"])

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        header = {key: state[key] for key in _STATE_KEYS if key != "model"}
        header["version"] = _STATE_VERSION
        header["layout"] = _LAYOUT
        header["has_model"] = state["model"] is not None
        blob = json.dumps(header, allow_nan=True).encode()
        data = _STATE_MAGIC + struct.pack("<Q", len(blob)) + blob + (state["model"] or b"")
        return data + struct.pack("<I", zlib.crc32(data))

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        n = len(_STATE_MAGIC)
        data = bytes(data)
        if data[:n] != _STATE_MAGIC or len(data) < n + 8 + 4:
            raise FmuError("fmi2DeSerializeFMUstate: the bytes are not a serialized state of this FMU")
        (crc,) = struct.unpack_from("<I", data, len(data) - 4)
        data = data[:-4]
        if crc != zlib.crc32(data):
            raise FmuError(f"fmi2DeSerializeFMUstate: corrupt serialized state: its checksum (CRC-32 "
                           f"{crc:08x}) does not match its bytes ({zlib.crc32(data):08x}), or it was "
                           "serialized by another version of this FMU; nothing was restored")
        (size,) = struct.unpack_from("<Q", data, n)
        try:
            header = json.loads(data[n + 8:n + 8 + size])
        except ValueError:
            raise FmuError("fmi2DeSerializeFMUstate: corrupt serialized state") from None
        if header.get("version") != _STATE_VERSION or header.get("layout") != _LAYOUT:
            raise FmuError("fmi2DeSerializeFMUstate: the state was serialized by another version of this FMU")
        if header.get("mode") not in (_INSTANTIATED, _INITIALIZATION, _STEP, _TERMINATED):
            raise FmuError("fmi2DeSerializeFMUstate: corrupt serialized state")
        model = bytes(data[n + 8 + size:]) if header["has_model"] else None
        return {**{key: header[key] for key in _STATE_KEYS if key != "model"}, "model": model}
