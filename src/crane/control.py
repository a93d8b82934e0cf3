"""Anti-sway control of the crane: LQR and ZVD designed on the model's own linearization.

The design and the law are the C library's (``fmu_src/control/control.h``, loaded by
:mod:`crane.native.controller`), the same code as the standalone controller FMU's; this
module holds the controller's tables (its axes, its FMU variables) and is the library's
client: ``Controller`` (the law over time), ``axis_model``, ``lqr_design``, ``zvd_shaper``,
``move_steps``, ``shaped_move`` (the design's pieces, for the tests and analyses).

Each drive axis is controlled on its own: the girder travel (input ``girder.a``, swing
theta_y of both ropes) and the trolley traverse (``trolley1.a`` = ``trolley2.a``, both
trolleys together, swing theta_x). The design model of an axis is the part of
``crane.linearize`` (of the design parameters: by default the rigid crane, N = M = 0) that
the axis's input reaches from rest, its controllable subspace.

Modes (the FMU's Integer parameter ``mode``):

- ``lqr``: discrete state feedback on position error, speed, swing angle and rate, designed
  at the sample time h on the zero-order-hold discretization with the one-step delay of a
  Jacobi co-simulation master (the controller's output reaches the crane one step after the
  measurement it was computed from: the design state is (x_k, u_k), the new output
  w = u_{k+1} = -K (x_k, u_k)). It tracks a reference: the zvd mode's shaped move at a
  fraction ``lqr.reference`` of the limits, as the design model's own response to it (its
  state, swing included, on the grid of the Jacobi timing), with the reference acceleration
  as feed-forward: the feedback acts only on what the crane does differently from the
  design model (two degrees of freedom). A steady-state Kalman filter of the same model
  estimates the state from the measurements (it also estimates the states the measurements
  do not determine, e.g. an elastic design's girder modes).
- ``zvd``: the zero-vibration-derivative shaper of the design model's swing mode (impulses
  1/4, 1/2, 1/4 at 0, T/2, T for zero damping) applied to a base move at the limits with a
  gentle final phase: over its last T/2 the base brakes at a deceleration such that the
  shaped command's last T/2, where the shaper's last impulse acts alone, covers exactly
  the positioning band ``approach.band`` (``shaped_move``). The cargo then leans
  least when the drive enters the band; open loop.
- ``trapezoid``: the plain trapezoid move at the limits, open loop (the reference the other
  two are judged against).

Every output respects the limits: |a| <= limit.a, and the speed one step ahead (known
exactly: the drives are prescribed) |v + h a| <= limit.v.
"""
from __future__ import annotations

import ctypes
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import native_control as _native
from .native import Message
from .parameters import Parameters
from .variables import Variable

MODES = {1: "lqr", 2: "zvd", 3: "trapezoid"}
_MAXS = 2 * (4 * 10 + 3) + 2          # CTL_MAXS of control.h: states of an axis model
_NMEAS = 6


@dataclass(frozen=True)
class Axis:
    """One drive axis: its input(s), and the measured outputs of the crane it reads."""
    name: str
    inputs: tuple          # crane inputs driven together
    position: str
    speed: str
    angles: tuple
    rates: tuple
    limit_a: str           # the controller's parameters of this axis's limits
    limit_v: str
    target: str

    @property
    def measured(self) -> tuple:
        return (self.position, self.speed, *self.angles, *self.rates)


AXES = (
    Axis("girder", ("girder.a",), "girder.y", "girder.speed", ("rope1.thetaY", "rope2.thetaY"),
         ("rope1.thetaYRate", "rope2.thetaYRate"), "limit.aGirder", "limit.vGirder", "target.y"),
    Axis("trolley", ("trolley1.a", "trolley2.a"), "trolley1.x", "trolley1.speed",
         ("rope1.thetaX", "rope2.thetaX"), ("rope1.thetaXRate", "rope2.thetaXRate"),
         "limit.aTrolley", "limit.vTrolley", "target.x"),
)


@dataclass(frozen=True)
class Tuning:
    """LQR weights of the regulated quantities (per measured unit squared) and of the
    acceleration (r, per (m/s2)^2), the reference move's fraction of the limits, the
    damping ratio the ZVD shaper assumes, and the positioning band (m) the shaped move's
    final phase covers (shaped_move)."""
    q_position: float = 10.0
    q_speed: float = 0.0
    q_angle: float = 100.0
    q_rate: float = 0.0
    r: float = 1.0
    reference: float = 1.0
    zvd_zeta: float = 0.0
    band: float = 0.01


class DesignError(ValueError):
    """A controller parameter that cannot be used, or a design that failed: the C library's
    message, which names the parameter (``name``, "" if none)."""

    def __init__(self, message: str, name: str = ""):
        super().__init__(message)
        self.name = name


# --------------------------------------------------------------------------- FMU variables

def _row(name, causality, kind, unit, start, description, min=None, max=None) -> Variable:
    """A row of the controller's table (its value reference is set below, by position)."""
    return Variable(0, name, causality, unit, description, kind,
                    None if causality == "output" else start, min, max)


def _design_variables():
    """design.<crane parameter>: the design model, one per physical crane parameter (not the
    initial state), with the crane's baseline as start, except the rigid N = M = 0."""
    from .parameters import PARAMETERS
    rigid = {"girder.modes": 0, "rope.modes": 0}
    return tuple(
        _row(f"design.{s.name}", "parameter", s.kind, s.unit,
             rigid.get(s.name, s.start), f"Design model: {s.description[0].lower()}{s.description[1:]}",
             s.min, s.max)
        for s in PARAMETERS if not s.name.startswith("init."))


_MEASURED = {
    "girder.y": "m", "girder.speed": "m/s", "trolley1.x": "m", "trolley1.speed": "m/s",
    "trolley2.x": "m", "trolley2.speed": "m/s", "rope1.thetaX": "rad", "rope1.thetaY": "rad",
    "rope2.thetaX": "rad", "rope2.thetaY": "rad", "rope1.thetaXRate": "rad/s",
    "rope1.thetaYRate": "rad/s", "rope2.thetaXRate": "rad/s", "rope2.thetaYRate": "rad/s",
}

_UNNUMBERED = (
    *(_row(name, "input", "Real", unit, 0.0, f"Measured {name} of the crane (connect to its output {name})")
      for name, unit in _MEASURED.items()),
    _row("target.y", "input", "Real", "m", 0.0, "Set-point of the girder position along y"),
    _row("target.x", "input", "Real", "m", 4.0, "Set-point of trolley 1 along x (both trolleys move together)"),
    _row("girder.a", "output", "Real", "m/s2", 0.0, "Girder travel acceleration command (connect to the crane's input girder.a)"),
    _row("trolley1.a", "output", "Real", "m/s2", 0.0, "Trolley 1 acceleration command (connect to the crane's input trolley1.a)"),
    _row("trolley2.a", "output", "Real", "m/s2", 0.0, "Trolley 2 acceleration command, equal to trolley1.a (connect to the crane's input trolley2.a)"),
    _row("mode", "parameter", "Integer", "", 1, "Controller: 1 = lqr (state feedback tracking the zvd move), 2 = zvd (ZVD-shaped move, open loop), 3 = trapezoid (plain, open loop)", 1, 3),
    _row("sampleTime", "parameter", "Real", "s", 0.01, "Sample time the controller is designed for; every communication step must be this long", 1e-6),
    _row("limit.aGirder", "parameter", "Real", "m/s2", 0.1, "Largest girder acceleration magnitude commanded", 0.0),
    _row("limit.vGirder", "parameter", "Real", "m/s", 0.5, "Largest girder speed magnitude the commands lead to", 0.0),
    _row("limit.aTrolley", "parameter", "Real", "m/s2", 0.1, "Largest trolley acceleration magnitude commanded", 0.0),
    _row("limit.vTrolley", "parameter", "Real", "m/s", 0.5, "Largest trolley speed magnitude the commands lead to", 0.0),
    _row("lqr.qPosition", "parameter", "Real", "1/m2", Tuning.q_position, "LQR weight of the position error", 0.0),
    _row("lqr.qSpeed", "parameter", "Real", "s2/m2", Tuning.q_speed, "LQR weight of the speed error", 0.0),
    _row("lqr.qAngle", "parameter", "Real", "1/rad2", Tuning.q_angle, "LQR weight of each swing angle", 0.0),
    _row("lqr.qRate", "parameter", "Real", "s2/rad2", Tuning.q_rate, "LQR weight of each swing rate", 0.0),
    _row("lqr.r", "parameter", "Real", "s4/m2", Tuning.r, "LQR weight of the acceleration command", 1e-12),
    _row("lqr.reference", "parameter", "Real", "1", Tuning.reference, "Fraction of the limits the LQR's reference move (the zvd move) uses; the rest is left to the feedback", 1e-3, 1.0),
    _row("zvd.zeta", "parameter", "Real", "1", Tuning.zvd_zeta, "Damping ratio of the swing the ZVD shaper is designed for", 0.0, 0.99),
    *_design_variables(),
    _row("approach.band", "parameter", "Real", "m", Tuning.band, "Positioning band of the zvd and lqr moves: their gentle final braking phase (the shaper's last half period) covers it", 1e-9),
)
# value references: the position in this table (append new variables at the end, never
# reorder: the numbers are the FMU's contract); ctl_config.h is generated from this table
VARIABLES: tuple[Variable, ...] = tuple(dataclasses.replace(v, vr=i) for i, v in enumerate(_UNNUMBERED))


PARAMETER_NAMES = tuple(v.name for v in VARIABLES if v.causality == "parameter")
INPUT_NAMES = tuple(v.name for v in VARIABLES if v.causality == "input")
OUTPUT_NAMES = tuple(v.name for v in VARIABLES if v.causality == "output")
START = {v.name: v.start for v in VARIABLES if v.causality == "parameter"}


# --------------------------------------------------------------------------- the C library

class _AxisModel(ctypes.Structure):
    _fields_ = [("n", ctypes.c_int), ("A", ctypes.c_double * (_MAXS * _MAXS)),
                ("b", ctypes.c_double * _MAXS), ("C", ctypes.c_double * (_NMEAS * _MAXS)),
                ("y0", ctypes.c_double * _NMEAS), ("swing_omega", ctypes.c_double),
                ("swing_zeta", ctypes.c_double)]


class _Lqr(ctypes.Structure):
    _fields_ = [("n", ctypes.c_int), ("K", ctypes.c_double * (_MAXS + 1)),
                ("Ad", ctypes.c_double * (_MAXS * _MAXS)), ("bd", ctypes.c_double * _MAXS),
                ("L", ctypes.c_double * (_MAXS * _NMEAS)), ("target", ctypes.c_double * _MAXS),
                ("residual_lqr", ctypes.c_double), ("residual_kalman", ctypes.c_double)]


class _Tuning(ctypes.Structure):
    _fields_ = [(f, ctypes.c_double) for f in ("q_position", "q_speed", "q_angle", "q_rate", "r",
                                                "reference", "zvd_zeta", "band")]


def _lib():
    lib = _native.lib(VARIABLES, AXES)
    sizes = (ctypes.c_size_t * 4)()
    lib.ctl_sizes(sizes)
    if (sizes[1], sizes[2], sizes[3]) != tuple(ctypes.sizeof(t) for t in (_AxisModel, _Lqr, _Tuning)):
        raise ImportError("crane.control: the structures differ from control.h's")
    return lib, sizes[0]


def _doubles(x):
    x = np.ascontiguousarray(x, dtype=float)
    return x, x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def _check(status: int, msg: Message):
    if status:
        raise DesignError(msg.message)


@dataclass(frozen=True)
class AxisModel:
    """The continuous design model of one axis, x' = A x + b u, y = C x + y0, in the C
    library's canonical modal coordinates (control.h: two per kept mode, then the drive's
    position and speed); y the axis's measured outputs (Axis.measured)."""
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    y0: np.ndarray
    swing_omega: float      # the swing mode's natural frequency (rad/s) and damping ratio
    swing_zeta: float

    def _struct(self) -> _AxisModel:
        n = self.A.shape[0]
        s = _AxisModel(n=n, swing_omega=self.swing_omega, swing_zeta=self.swing_zeta)
        ctypes.memmove(s.A, np.ascontiguousarray(self.A, float).ctypes.data, 8 * n * n)
        ctypes.memmove(s.b, np.ascontiguousarray(self.b, float).ctypes.data, 8 * n)
        ctypes.memmove(s.C, np.ascontiguousarray(self.C, float).ctypes.data, 8 * _NMEAS * n)
        ctypes.memmove(s.y0, np.ascontiguousarray(self.y0, float).ctypes.data, 8 * _NMEAS)
        return s


def _axis_model_of(s: _AxisModel) -> AxisModel:
    n = s.n
    return AxisModel(np.array(s.A[:n * n]).reshape(n, n), np.array(s.b[:n]),
                     np.array(s.C[:_NMEAS * n]).reshape(_NMEAS, n), np.array(s.y0[:]),
                     s.swing_omega, s.swing_zeta)


def axis_models(params: Parameters, reduce: bool = True) -> list[AxisModel]:
    """The design model of each axis (AXES order) of the crane of params, linearized about
    its static equilibrium by the C library (ctl_linearize, ctl_axis_model_of); with reduce
    the slow modes the measurements see, else every mode the axis's input reaches."""
    lib, lin_size = _lib()
    par, p = _doubles(params.validate().values())
    lin, msg = (ctypes.c_char * lin_size)(), Message()
    _check(lib.ctl_linearize(p, lin, ctypes.byref(msg)), msg)
    models = []
    for i in range(len(AXES)):
        s = _AxisModel()
        _check(lib.ctl_axis_model_of(lin, i, int(reduce), ctypes.byref(s), ctypes.byref(msg)), msg)
        models.append(_axis_model_of(s))
    return models


def axis_model(params: Parameters, axis: Axis, reduce: bool = True) -> AxisModel:
    """The design model of one axis (axis_models)."""
    return axis_models(params, reduce)[AXES.index(axis)]


def linearization(params: Parameters) -> dict:
    """The C library's linearization (control.h, ctl_linearization) as arrays: A, B, C, D,
    y0 (the crane's outputs), T, G, mass, stiffness, damping, and n, k."""
    lib, lin_size = _lib()
    par, p = _doubles(params.validate().values())
    buf, msg = (ctypes.c_char * lin_size)(), Message()
    _check(lib.ctl_linearize(p, buf, ctypes.byref(msg)), msg)
    from .outputs import OUTPUT_NAMES as crane_outputs
    maxk = 4 * 10 + 3
    maxx, nout = 2 * maxk + 6, len(crane_outputs)
    ints = np.frombuffer(buf, dtype=np.int32, count=2)
    n, k = int(ints[0]), int(ints[1])
    data = np.frombuffer(buf, dtype=float, offset=8)
    shapes = [("A", maxx * maxx), ("B", maxx * 3), ("C", nout * maxx), ("D", nout * 3), ("y0", nout),
              ("q0", maxk + 1), ("T", (maxk + 1) * maxk), ("G", (maxk + 1) * 3), ("mass", maxk * maxk),
              ("stiffness", maxk * maxk), ("damping", maxk * maxk)]
    out, at = {"n": n, "k": k}, 0
    for name, size in shapes:
        out[name] = data[at:at + size].copy()
        at += size
    N = 2 * k + 6
    out["A"] = out["A"][:N * N].reshape(N, N)
    out["B"] = out["B"][:N * 3].reshape(N, 3)
    out["C"] = out["C"][:nout * N].reshape(nout, N)
    out["D"] = out["D"].reshape(nout, 3)
    out["q0"] = out["q0"][:n]
    out["T"] = out["T"][:n * k].reshape(n, k)
    out["G"] = out["G"][:n * 3].reshape(n, 3)
    for name in ("mass", "stiffness", "damping"):
        out[name] = out[name][:k * k].reshape(k, k)
    return out


@dataclass(frozen=True)
class LqrDesign:
    K: np.ndarray             # gain on (x_k, u_k): w = -K (x, u)
    Ad: np.ndarray
    bd: np.ndarray
    C: np.ndarray
    L: np.ndarray             # Kalman gain (current estimator)
    target: np.ndarray        # the state of a unit displacement at rest
    residual_lqr: float       # the Riccati equations' residuals (relative)
    residual_kalman: float


def lqr_design(model: AxisModel, h: float, tuning: Tuning) -> LqrDesign:
    """The delayed discrete LQR of one axis and its Kalman filter (C: ctl_lqr_design)."""
    lib, _ = _lib()
    d, msg = _Lqr(), Message()
    t = _Tuning(*dataclasses.astuple(tuning))
    _check(lib.ctl_lqr_design(ctypes.byref(model._struct()), h,
                              ctypes.cast(ctypes.byref(t), ctypes.POINTER(ctypes.c_double)),
                              ctypes.byref(d), ctypes.byref(msg)), msg)
    n = d.n
    return LqrDesign(np.array(d.K[:n + 1]), np.array(d.Ad[:n * n]).reshape(n, n), np.array(d.bd[:n]),
                     model.C.copy(), np.array(d.L[:n * _NMEAS]).reshape(n, _NMEAS),
                     np.array(d.target[:n]), d.residual_lqr, d.residual_kalman)


def zvd_shaper(omega: float, zeta: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and delays (in steps of h) of the ZVD shaper of a mode omega (rad/s), zeta."""
    lib, _ = _lib()
    amp, delay = (ctypes.c_double * 3)(), (ctypes.c_int * 3)()
    lib.ctl_zvd_shaper(omega, zeta, h, amp, delay)
    return np.array(amp[:]), np.array(delay[:])


_PLAN_CAP = 65536   # CTL_MAXPLAN


def move_steps(distance: float, a_max: float, v_max: float, h: float,
               a_final: float | None = None, t_final: float = 0.0) -> np.ndarray:
    """Accelerations (m/s2), one per step of h, of a rest-to-rest move of ``distance`` (m)
    with |a| <= a_max, |v| <= v_max, and over its last t_final (s) a gentle final phase at
    a_final (none by default: the trapezoid); ctl_move_steps."""
    lib, _ = _lib()
    out = (ctypes.c_double * _PLAN_CAP)()
    n = lib.ctl_move_steps(distance, a_max, v_max, h, 0.0 if a_final is None else a_final, t_final, out, _PLAN_CAP)
    if n < 0:
        raise DesignError(f"the move of {distance} m takes more than {_PLAN_CAP} steps")
    return np.array(out[:n])


def shaped_move(distance: float, a_max: float, v_max: float, h: float, shaper, band: float) -> np.ndarray:
    """The zvd mode's command (ctl_shaped_move): the shaper (amplitudes, delays) applied to
    a base move whose final phase covers the positioning band ``band`` (m)."""
    lib, _ = _lib()
    amp, delay = shaper
    out = (ctypes.c_double * _PLAN_CAP)()
    n = lib.ctl_shaped_move(distance, a_max, v_max, h, (ctypes.c_double * 3)(*amp),
                            (ctypes.c_int * 3)(*map(int, delay)), band, out, _PLAN_CAP)
    if n < 0:
        raise DesignError(f"the move of {distance} m takes more than {_PLAN_CAP} steps")
    return np.array(out[:n])


def closed_loop_eigenvalues(design: LqrDesign, plant: AxisModel, h: float) -> np.ndarray:
    """Eigenvalues (continuous, 1/s: log(z)/h) of an LQR axis (its design) in the loop with
    a linear plant (e.g. an elastic crane's axis model), in the Jacobi timing: state (x_k,
    u_k, u_k-1, estimate_k-1), x_k+1 = Ad x_k + bd u_k, u_k+1 = -Kx e_k - Ku u_k with the
    estimate e_k = (I - LC)(Ad e_k-1 + bd u_k-1) + L (C x_k). An analysis for the tests
    (numpy), not the law."""
    import scipy.linalg
    N, m = plant.A.shape[0], design.Ad.shape[0]
    Phi = scipy.linalg.expm(np.block([[plant.A, plant.b[:, None]], [np.zeros((1, N + 1))]]) * h)
    Ad, bd = Phi[:N, :N], Phi[:N, N]
    IL = np.eye(m) - design.L @ design.C
    Af, bf = IL @ design.Ad, IL @ design.bd
    Kx, Ku = design.K[:-1], design.K[-1]
    estimate = np.zeros((m, N + 2 + m))
    estimate[:, :N] = design.L @ plant.C
    estimate[:, N + 1] = bf
    estimate[:, N + 2:] = Af
    S = np.zeros((N + 2 + m, N + 2 + m))
    S[:N, :N], S[:N, N] = Ad, bd
    S[N] = -Kx @ estimate
    S[N, N] -= Ku
    S[N + 1, N] = 1.0
    S[N + 2:] = estimate
    with np.errstate(divide="ignore", invalid="ignore"):   # z = 0 (a pure delay): -inf
        return np.log(np.linalg.eigvals(S).astype(complex)) / h


# --------------------------------------------------------------------------- controller

class Controller:
    """The controller of a set of parameter values (the FMU's, by name; START for the rest):
    the C library's prepared design (ctl_prepare) and its state in time. ``step`` turns the
    crane's outputs at t_k and the targets into the next commands, one sample of
    ``sampleTime`` per call; DesignError names a bad parameter."""

    def __init__(self, values: dict | None = None, **named):
        values = {**START, **(values or {}), **named}
        unknown = sorted(set(values) - set(PARAMETER_NAMES))
        if unknown:
            raise DesignError(f"unknown controller parameter {unknown[0]}", unknown[0])
        lib, _ = _lib()
        self._lib = lib
        self.values = values
        self.h = float(values["sampleTime"])
        self._par, self._p = _doubles([float(values[n]) for n in PARAMETER_NAMES])
        self._model = (ctypes.c_char * lib.ctl_model_size())()
        self._state = (ctypes.c_char * lib.ctl_state_size())()
        msg = Message()
        status = lib.ctl_prepare(self._model, self._p, ctypes.byref(msg))
        if status:
            name = PARAMETER_NAMES[msg.parameter] if 0 <= msg.parameter < len(PARAMETER_NAMES) else ""
            raise DesignError(msg.message, name)
        _check(lib.ctl_initialize(self._model, 0.0, self._state, ctypes.byref(msg)), msg)
        self._in, self._inp = _doubles(np.zeros(len(INPUT_NAMES)))
        self._out, self._outp = _doubles(np.zeros(len(OUTPUT_NAMES)))
        self._msg = Message()

    def sample(self, inputs: np.ndarray, step: float | None = None) -> np.ndarray:
        """The commands (OUTPUT_NAMES order, m/s2) from the inputs (INPUT_NAMES order) of one
        communication step (ctl_step; by default a sample)."""
        self._in[:] = inputs
        status = self._lib.ctl_step(self._model, self._state, self.h if step is None else step,
                                    self._inp, self._outp, ctypes.byref(self._msg))
        if status:
            raise DesignError(self._msg.message)
        return self._out.copy()

    def step(self, measured: dict, targets: dict) -> dict:
        """Crane inputs (girder.a, trolley1.a, trolley2.a) from the crane's outputs and the
        targets (by name)."""
        given = {**measured, **targets}
        return dict(zip(OUTPUT_NAMES, self.sample([float(given[n]) for n in INPUT_NAMES]).tolist()))


def from_parameters(values: dict) -> Controller:
    """The controller of the FMU's parameter values (by name); DesignError names a bad one."""
    return Controller(values)
