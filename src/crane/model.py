"""One crane in time, from Python: a thin client of the C core (``fmu_src/core/crane.h``).

The prepared equations and the state live in C memory; a saved state is the state's bytes,
and restoring it continues bit for bit. Checks, messages and numerics are the core's.
"""
from __future__ import annotations

import ctypes
import warnings

import numpy as np

from . import native
from .outputs import OUTPUT_NAMES
from .parameters import PARAMETERS, ParameterError, Parameters

_dbl_p = ctypes.POINTER(ctypes.c_double)
_NOUT = len(OUTPUT_NAMES)


class SolverError(RuntimeError):
    """The integration failed (divergence, non-finite state); the state is unchanged."""


class InputError(ValueError):
    """A non-finite or otherwise unusable input; the message names the input."""


class RangeWarning(UserWarning):
    """The crane nears the edge of the model's range of validity (README, "Range of
    validity"): a large girder deflection, rope strain or swing angle. Past the hard limits
    the core fails instead."""


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_dbl_p)


def _doubles(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def _raise(msg: native.Message, params: Parameters):
    if msg.status in (native.BAD_PARAMETER, native.NO_STATIC_SOLUTION) and msg.parameter >= 0:
        raise ParameterError.from_core(msg, params)
    if msg.status in native.INPUT_FAILURES:
        raise InputError(msg.message)
    raise SolverError(msg.message)


def relative_tolerance(tolerance: float, model=None) -> tuple[str, bool]:
    """The core's check of an importer's tolerance (and, given a prepared model's struct,
    its setting there): (the core's text, whether the tolerance was clamped to the range
    [1e-12, 1e-3]); ValueError if it is not a positive number."""
    msg = native.Message()
    if native.lib.crane_set_relative_tolerance(model, float(tolerance), ctypes.byref(msg)):
        raise ValueError(msg.message)
    return msg.message, bool(msg.warning)


class Equations:
    """The core's prepared equations for one parameter set (statics, tests, linearization)."""

    def __init__(self, params: Parameters, rtol: float = 1e-7, atol: float = 1e-9,
                 h_max: float = 0.05):
        self.params = params
        self.n = params.n_coordinates
        self.struct = native.new_buffer(native.MODEL_SIZE)
        par = (ctypes.c_double * len(PARAMETERS))(*params.values())
        msg = native.Message()
        if native.lib.crane_prepare(self.struct, par, ctypes.byref(msg)):
            _raise(msg, params)
        if native.lib.crane_set_tolerances(self.struct, rtol, atol, h_max):
            raise ValueError(f"solver settings rtol = {rtol}, atol = {atol}, h_max = {h_max} "
                             "must all be > 0")

    def set_relative_tolerance(self, tolerance: float) -> tuple[str, bool]:
        """An importer's tolerance as the integrator's relative tolerance (the core's rule,
        crane_set_relative_tolerance: clamped to its range, the absolute tolerance scaled
        with it); (what was set, whether it was clamped). ValueError if not positive."""
        return relative_tolerance(tolerance, self.struct)

    def static(self, q, pos, vel=(0, 0, 0), acc=(0, 0, 0), qd=None):
        """Mass matrix, generalized force, constraint gradient and value at a state."""
        n = self.n
        q = _doubles(q)
        qd = np.zeros(n) if qd is None else _doubles(qd)
        Mm, f, Phiq, Phi = np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(1)
        args = [_doubles(x) for x in (pos, vel, acc)]
        native.lib.crane_equations(self.struct, *map(_ptr, args), _ptr(q), _ptr(qd), _ptr(Mm),
                                   _ptr(f), _ptr(Phiq), _ptr(Phi))
        return Mm, f, Phiq, Phi[0]

    def solver(self) -> dict:
        """The integration method, "explicit" (DOP853) or "stiff" (RADAU5), as solver.method
        asks or the core chose; the highest eigenfrequency omega_max (rad/s) of the crane at
        its undeformed state, the coordinate index top (-1: unknown) its mode moves most, and
        the modes ``modes.dampAbove`` damps: how many (damped) and the lowest one's frequency
        damped_from (Hz; NaN: none)."""
        info = np.zeros(5)
        native.lib.crane_solver_info(self.struct, _ptr(info))
        return {"method": {1: "explicit", 2: "stiff"}[int(info[0])], "omega_max": info[1],
                "top": int(info[2]), "damped": int(info[3]), "damped_from": info[4]}

    def outputs(self, q, qd, drives, acc=(0.0, 0.0, 0.0)) -> dict:
        """The outputs at any state: drives = (Y, Y', X1, X1', X2, X2'), SI units."""
        drv = _doubles(drives).copy()
        drv[0] -= self.params.Y0
        state = native.new_buffer(native.STATE_SIZE)
        native.lib.crane_make_state(self.struct, 0.0, _ptr(_doubles(q)), _ptr(_doubles(qd)),
                                    _ptr(drv), _ptr(_doubles(acc)), state)
        out, msg = np.zeros(_NOUT), native.Message()
        if native.lib.crane_outputs(self.struct, state, _ptr(out), ctypes.byref(msg)):
            raise SolverError(msg.message)
        return dict(zip(OUTPUT_NAMES, out))

    def free_equilibrium(self) -> tuple[np.ndarray, float]:
        """The static equilibrium with no swing angle held (drives at rest at their initial
        positions): coordinates q and the constraint multiplier lambda (N/m)."""
        q, lam, msg = np.zeros(self.n), np.zeros(1), native.Message()
        if native.lib.crane_free_equilibrium(self.struct, _ptr(q), _ptr(lam), ctypes.byref(msg)):
            _raise(msg, self.params)
        return q, lam[0]

    def accelerations(self, q, qd, pos, vel, acc):
        """q'' and the constraint multiplier lambda at a state."""
        qdd, lam = np.zeros(self.n), np.zeros(1)
        args = [_doubles(x) for x in (pos, vel, acc, q, qd)]
        status = native.lib.crane_accelerations(self.struct, *map(_ptr, args), _ptr(qdd), _ptr(lam))
        if status:
            raise SolverError(native.lib.crane_status_text(status).decode())
        return qdd, lam[0]


class CraneModel:
    """The crane from its initial state at time t0 (s); advance() moves it on in time."""

    def __init__(self, params: Parameters, t0: float = 0.0, rtol: float = 1e-7,
                 atol: float = 1e-9, h_max: float = 0.05, warn: bool = True):
        """warn: issue each range warning as a Python RangeWarning too; all are collected in
        the list self.warnings either way."""
        self.params = params
        self.warnings: list[str] = []
        self._warn = warn
        self.equations = Equations(params, rtol, atol, h_max)
        self._model = self.equations.struct
        self.n = params.n_coordinates
        self._state = native.new_buffer(native.STATE_SIZE)
        self._msg = native.Message()
        self._msg_ref = ctypes.byref(self._msg)
        if native.lib.crane_initialize(self._model, t0, self._state, self._msg_ref):
            _raise(self._msg, params)
        self._note_warning()
        self._out = np.zeros(_NOUT)
        self._out_ptr = _ptr(self._out)
        self._compute_outputs()

    @property
    def t(self) -> float:
        return native.lib.crane_time(self._state)

    def _vectors(self):
        q, qd, drv = np.zeros(self.n), np.zeros(self.n), np.zeros(6)
        native.lib.crane_state_vectors(self._model, self._state, _ptr(q), _ptr(qd), _ptr(drv))
        return q, qd, drv

    @property
    def q(self) -> np.ndarray:
        return self._vectors()[0]

    @property
    def qd(self) -> np.ndarray:
        return self._vectors()[1]

    @property
    def stats(self) -> dict:
        """The integrator's counters since initialization: right-hand-side evaluations,
        accepted and rejected steps, the next step size (s); for the stiff method also its
        Jacobians, LU decompositions and linear solves."""
        s = np.zeros(7)
        native.lib.crane_stats(self._state, _ptr(s))
        names = ("nfev", "nstep", "nreject", "h", "njac", "ndec", "nsol")
        return {k: (v if k == "h" else int(v)) for k, v in zip(names, s)}

    def advance(self, t_end: float, acc=(0.0, 0.0, 0.0)) -> None:
        """Integrate to t_end (s) with drive accelerations (girder, trolley 1, trolley 2),
        m/s2, held constant, and compute the outputs there. Raises InputError or
        SolverError; the state and outputs are then unchanged."""
        buf = (ctypes.c_double * 3)(*acc)
        if native.lib.crane_step(self._model, self._state, t_end, buf, self._out_ptr,
                                 self._msg_ref):
            _raise(self._msg, self.params)
        if self._msg.warning:
            self._note_warning()

    def _note_warning(self) -> None:
        if self._msg.warning:
            self.warnings.append(self._msg.message)
            if self._warn:
                warnings.warn(self._msg.message, RangeWarning, stacklevel=3)

    def outputs(self) -> np.ndarray:
        """All outputs at the current time, in the order of crane.outputs.OUTPUTS, SI units."""
        return self._out.copy()

    def outputs_into(self, out: np.ndarray) -> None:
        """outputs() written into out (a float64 array of len(OUTPUTS), e.g. a slice of a
        larger buffer): same order and SI units, without allocating an array per call."""
        out[...] = self._out  # numpy's quickest copy into a whole array (quicker than out[:])

    def _compute_outputs(self) -> None:
        if native.lib.crane_outputs(self._model, self._state, self._out_ptr, self._msg_ref):
            raise SolverError(self._msg.message)

    def output_dict(self) -> dict:
        return dict(zip(OUTPUT_NAMES, self.outputs()))

    def get_state(self) -> bytes:
        return bytes(self._state)

    def set_state(self, data: bytes) -> None:
        """Restore a state from get_state(); ValueError if it is not one of this crane's."""
        size = ctypes.sizeof(self._state)
        if len(data) != size:
            raise ValueError(f"a saved crane state has {size} bytes, not {len(data)}")
        state = type(self._state).from_buffer_copy(data)
        if native.lib.crane_check_state(self._model, state, self._msg_ref):
            raise ValueError(self._msg.message)
        self._state = state
        self._compute_outputs()


__all__ = ["CraneModel", "Equations", "SolverError", "InputError", "ParameterError", "RangeWarning"]
