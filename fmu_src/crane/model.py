"""One crane in time: prepared equations, the integrator's state, outputs, saved states.

The state (coordinates, velocities, drives, the integrator's next step size) lives in one
C struct, so a saved state is its bytes and restoring it continues bit for bit.
"""
from __future__ import annotations

import ctypes
import math

import numpy as np

from . import equations, native
from .outputs import INPUT_NAMES, OUTPUT_NAMES
from .parameters import ParameterError, Parameters

DEFAULT_RTOL = 1e-7
DEFAULT_ATOL = 1e-9
DEFAULT_H_MAX = 0.05

_dbl_p = ctypes.POINTER(ctypes.c_double)


class SolverError(RuntimeError):
    """The integration failed (divergence, non-finite state); the state is unchanged."""


class InputError(ValueError):
    """A non-finite or otherwise unusable input; the message names the input."""


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_dbl_p)


class Equations:
    """The kernel's equations for one parameter set, callable from Python (statics, tests)."""

    def __init__(self, params: Parameters, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL,
                 h_max=DEFAULT_H_MAX):
        self.params = params
        self.n = params.n_coordinates
        self.struct = equations.prepare(params, rtol, atol, h_max)

    def static(self, q, pos, vel=(0, 0, 0), acc=(0, 0, 0), qd=None):
        """Mass matrix, generalized force, constraint gradient and value at a state."""
        n = self.n
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.zeros(n) if qd is None else np.ascontiguousarray(qd, dtype=float)
        Mm, f, Phiq, Phi = np.zeros((n, n)), np.zeros(n), np.zeros(n), np.zeros(1)
        args = [np.ascontiguousarray(x, dtype=float) for x in (pos, vel, acc)]
        native.lib.crane_equations(ctypes.byref(self.struct), *map(_ptr, args), _ptr(q),
                                   _ptr(qd), _ptr(Mm), _ptr(f), _ptr(Phiq), _ptr(Phi))
        return Mm, f, Phiq, Phi[0]

    def outputs(self, q, qd, drives, acc=(0.0, 0.0, 0.0)) -> dict:
        """The outputs at any state: drives = (Y, Y', X1, X1', X2, X2'), SI units."""
        n = self.n
        s = native.State()
        s.y[:n], s.y[n:2 * n], s.drv[:] = list(q), list(qd), list(drives)
        out, acc = np.zeros(native.NOUT), np.ascontiguousarray(acc, dtype=float)
        status = native.lib.crane_outputs(ctypes.byref(self.struct), ctypes.byref(s), _ptr(acc),
                                          _ptr(out))
        if status:
            raise SolverError(native.STATUS[status])
        return dict(zip(OUTPUT_NAMES, out))

    def accelerations(self, q, qd, pos, vel, acc):
        """q'' and the constraint multiplier lambda at a state."""
        n = self.n
        qdd, lam = np.zeros(n), np.zeros(1)
        args = [np.ascontiguousarray(x, dtype=float) for x in (pos, vel, acc, q, qd)]
        status = native.lib.crane_accelerations(ctypes.byref(self.struct), *map(_ptr, args),
                                                _ptr(qdd), _ptr(lam))
        if status:
            raise SolverError(native.STATUS[status])
        return qdd, lam[0]


class CraneModel:
    """The crane from its initial state at time t0; advance() moves it on in time."""

    def __init__(self, params: Parameters, t0: float = 0.0, rtol: float = DEFAULT_RTOL,
                 atol: float = DEFAULT_ATOL, h_max: float = DEFAULT_H_MAX):
        from .equilibrium import initial_coordinates

        self.params = params.validate()
        self.equations = Equations(params, rtol, atol, h_max)
        self._model = self.equations.struct
        n = params.n_coordinates
        self.n = n
        s = native.State()
        s.t = t0
        s.y[:n] = initial_coordinates(self.equations)
        s.drv[:] = [params.Y0, 0.0, params.X1_0, 0.0, params.X2_0, 0.0]
        s.h = 0.0
        self._set(s, (ctypes.c_double * 3)())
        self._out = np.zeros(native.NOUT)
        self._out_ptr = _ptr(self._out)
        self._model_ref = ctypes.byref(self._model)
        self._compute_outputs()

    def _set(self, state: native.State, acc) -> None:
        self._state, self._state_ref = state, ctypes.byref(state)
        self._acc = acc      # the accelerations of the last step (they enter the outputs)

    @property
    def t(self) -> float:
        return self._state.t

    @property
    def q(self) -> np.ndarray:
        return np.array(self._state.y[: self.n])

    @property
    def qd(self) -> np.ndarray:
        return np.array(self._state.y[self.n: 2 * self.n])

    @property
    def stats(self) -> dict:
        s = self._state
        return {"nfev": int(s.nfev), "nstep": int(s.nstep), "nreject": int(s.nreject), "h": s.h}

    def advance(self, t_end: float, acc=(0.0, 0.0, 0.0)) -> None:
        """Integrate to t_end (s) with drive accelerations (girder, trolley 1, trolley 2),
        m/s2, held constant, and compute the outputs there. Raises InputError or
        SolverError; the state and outputs are then unchanged."""
        buf = (ctypes.c_double * 3)(*acc)
        status = native.lib.crane_step(self._model_ref, self._state_ref, t_end, buf,
                                       self._out_ptr)
        if status:
            raise self._failure(status, t_end, buf)
        self._acc = buf

    def _failure(self, status: int, t_end: float, acc) -> Exception:
        t = self._state.t
        if status not in native.INPUT_FAILURES:
            return SolverError(f"integration from t = {t:.6g} s to {t_end:.6g} s failed: "
                               f"{native.STATUS[status]}")
        for name, a in zip(INPUT_NAMES, acc):
            if not math.isfinite(a):
                return InputError(f"input {name} = {a} is not finite")
        if status == native.BAD_TIME:
            return InputError(f"end time {t_end} is not a finite time after {t}")
        k = native.TROLLEY_OFF.index(status) + 1
        x, v, a = self._state.drv[2 * k], self._state.drv[2 * k + 1], acc[k]
        dt = t_end - t
        x_end = x + v * dt + 0.5 * a * dt * dt
        return InputError(f"input trolley{k}.a = {a} drives trolley{k} off the girder within "
                          f"[{t:.6g}, {t_end:.6g}] s (x = {x:.6g} m -> {x_end:.6g} m, "
                          f"outside [0, {self.params.L}] m)")

    def outputs(self) -> np.ndarray:
        """All outputs at the current time, in the order of crane.outputs.OUTPUTS, SI units."""
        return self._out.copy()

    def outputs_into(self, out: np.ndarray) -> None:
        """outputs() written into out (a float64 array of len(OUTPUTS), e.g. a slice of a
        larger buffer): same order and SI units, without allocating an array per call."""
        out[...] = self._out  # numpy's quickest copy into a whole array (quicker than out[:])

    def _compute_outputs(self) -> None:
        status = native.lib.crane_outputs(self._model_ref, self._state_ref, self._acc,
                                          self._out_ptr)
        if status:
            raise SolverError(f"outputs at t = {self.t:.6g} s: {native.STATUS[status]}")

    def output_dict(self) -> dict:
        return dict(zip(OUTPUT_NAMES, self.outputs()))

    def get_state(self) -> bytes:
        return bytes(self._state) + bytes(self._acc)

    def set_state(self, data: bytes) -> None:
        size = ctypes.sizeof(native.State)
        if len(data) != size + 24:
            raise ValueError(f"a saved crane state has {size + 24} bytes, not {len(data)}")
        old = self._state, self._acc
        self._set(native.State.from_buffer_copy(data[:size]),
                  (ctypes.c_double * 3).from_buffer_copy(data[size:]))
        try:
            self._compute_outputs()
        except SolverError:
            self._set(*old)
            self._compute_outputs()
            raise


__all__ = ["CraneModel", "Equations", "SolverError", "InputError", "ParameterError"]
