"""The controller's design and law as they were in Python (numpy, scipy) before the C library:
the tests' reference for the C design (control.h), run on the same design models.

The axes, modes and tuning defaults are ``crane.control``'s (declared once); the design
numerics below are the old implementation, kept as an independent reference.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from crane.control import AXES, MODES, Axis, Tuning  # noqa: F401  (the facts; the numerics are this file's)
from crane.linearization import linearize
from crane.parameters import Parameters

MEASUREMENT_NOISE = (1e-6, 1e-6, 1e-6, 1e-6, 1e-2, 1e-2)
SLOW_MODES = 20.0   # rad/s: the design model keeps the modes below this (see axis_model)


class DesignError(ValueError):
    """A controller parameter that cannot be used; the message names it."""

    def __init__(self, name, value, allowed):
        super().__init__(f"invalid controller parameter {name} = {value!r}: must be {allowed}")
        self.name = name


# --------------------------------------------------------------------------- design model

@dataclass(frozen=True)
class AxisModel:
    """The continuous design model of one axis, x' = A x + b u, y = C x (+ y0), x the
    coordinates of its controllable subspace; y the axis's measured outputs (Axis.measured)."""
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    y0: np.ndarray
    swing_omega: float      # the swing mode's natural frequency (rad/s) and damping ratio
    swing_zeta: float


def axis_model(lin, axis: Axis, reduce: bool = True) -> AxisModel:
    """The design model of one axis from a linearization, in real modal coordinates: the
    axis's drive (position p and speed v of its drives moving together) and the crane's
    mechanical modes its input reaches (through the acceleration or the drive's motion);
    with reduce only those below SLOW_MODES that its measurements see. The modes are the
    eigenvectors of the mechanical block of A (the drives, a double integrator, stay as
    they are: exact, and never an ill-conditioned Jordan block in an eigen-decomposition).

    Dropping a mode the measurements do not see is exact for the measurements; an undamped
    one kept would leave the Kalman filter's Riccati equation without a solution. The fast
    modes (30-90 rad/s here, far above the control's bandwidth) would only make the design
    ill-conditioned."""
    k = lin.n_independent
    mech, drive = slice(0, 2 * k), slice(2 * k, 2 * k + 6)
    columns = [lin.input_names.index(name) for name in axis.inputs]
    b_full = lin.B[:, columns].sum(axis=1)
    d = b_full[2 * k + 3:]                     # which drives move (speed rows of B)
    D = np.zeros((6, 2))                       # drive states (dp, dv) = D (p, v)
    D[:3, 0] = D[3:, 1] = d
    rows = [lin.output_names.index(name) for name in axis.measured]
    A_mm, A_md = lin.A[mech, mech], lin.A[mech, drive] @ D
    lam, V = np.linalg.eig(A_mm)
    W = np.linalg.inv(V)
    forcing = np.column_stack([A_md, b_full[mech]])       # of the modes by p, v and u
    C_mech = lin.C[rows][:, mech]
    scale_f = np.max(np.abs(W @ forcing))
    scale_c = np.max(np.abs(C_mech @ V))
    basis, rest = [], []                        # real basis vectors: kept modes, the others
    for cluster in _clusters(lam):
        # equal frequencies (the rigid crane's two sways): the combinations the input
        # reaches, from the singular vectors of the cluster's forcing
        U, sv, _ = np.linalg.svd(W[cluster] @ forcing)
        reached = int(np.sum(sv > 1e-8 * scale_f))
        Vc = V[:, cluster] @ U
        for j in range(len(cluster)):
            v, l = Vc[:, j], lam[cluster[0]]
            real = [v.real, v.imag] if l.imag > 0 else [v.real]
            seen = np.max(np.abs(C_mech @ v)) > 1e-8 * scale_c
            keep = j < reached and (not reduce or (abs(l) < SLOW_MODES and seen))
            (basis if keep else rest).extend(real)
    n = len(basis)
    S = np.column_stack(basis) if basis else np.zeros((2 * k, 0))
    P = np.linalg.inv(np.column_stack(basis + rest))[:n]   # the kept modes' coordinates
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = P @ A_mm @ S
    A[:n, n:] = P @ A_md
    A[n, n + 1] = 1.0
    b = np.concatenate([P @ b_full[mech], [0.0, 1.0]])
    C = np.column_stack([C_mech @ S, lin.C[rows][:, drive] @ D])
    omega, zeta = _swing_mode(A[:n, :n], b[:n], C[2, :n])
    return AxisModel(A, b, C, lin.y0[rows], omega, zeta)


def _clusters(lam, tol=1e-6):
    """Indices of the eigenvalues with imag >= 0 grouped by equal value (relative tol)."""
    scale = max(np.max(np.abs(lam)), 1.0)
    groups = []
    for i in np.argsort(np.abs(lam)):
        if lam[i].imag < 0:
            continue
        for g in groups:
            if abs(lam[g[0]] - lam[i]) < tol * scale:
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


def _swing_mode(A, b, c_angle):
    """The oscillatory mode that moves the swing angle most under the axis's input: the
    largest low-frequency gain |c v| |w b| / |lambda|^2 of the angle among the complex
    eigenvalue pairs (a mode's share of the angle's static response to an acceleration).
    A, b, c_angle of the mechanical modes alone: with the drive's double integrator the
    eigenvectors are (nearly) defective, and their inverse garbage."""
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    best, score = None, -1.0
    for i, l in enumerate(lam):
        if l.imag <= 0:
            continue
        residue = abs(c_angle @ V[:, i]) * abs(W[i] @ b) / abs(l) ** 2
        if residue > score:
            best, score = l, residue
    if best is None:
        raise DesignError("design", "-", "a design model with a swinging cargo")
    return abs(best), -best.real / abs(best)


def discretize(A, b, h):
    """Zero-order hold: x_{k+1} = Ad x_k + bd u_k."""
    n = A.shape[0]
    Phi = scipy.linalg.expm(np.block([[A, b[:, None]], [np.zeros((1, n + 1))]]) * h)
    return Phi[:n, :n], Phi[:n, n]


@dataclass(frozen=True)
class LqrDesign:
    K: np.ndarray             # gain on (x_k, u_k): w = -K (x, u)
    Ad: np.ndarray
    bd: np.ndarray
    C: np.ndarray
    L: np.ndarray             # Kalman gain (current estimator)
    target: np.ndarray        # the state of a unit displacement at rest


def lqr_design(model: AxisModel, h: float, tuning: Tuning) -> LqrDesign:
    """The delayed discrete LQR of one axis (module doc) and its Kalman filter."""
    Ad, bd = discretize(model.A, model.b, h)
    n = Ad.shape[0]
    W = np.diag([tuning.q_position, tuning.q_speed, tuning.q_angle, tuning.q_angle,
                 tuning.q_rate, tuning.q_rate])
    # the cost's weight on the regulated outputs, with a trace of every state so that modes
    # the measurements do not see (an elastic design's girder) keep the Riccati solution unique
    Q = model.C.T @ W @ model.C
    Q += 1e-6 * np.trace(Q) / n * np.eye(n)
    As = np.block([[Ad, bd[:, None]], [np.zeros((1, n + 1))]])
    Bs = np.concatenate([np.zeros(n), [1.0]])[:, None]
    Qs = scipy.linalg.block_diag(Q, np.zeros((1, 1)))
    R = np.array([[tuning.r]])
    P = scipy.linalg.solve_discrete_are(As, Bs, Qs, R)
    K = np.linalg.solve(R + Bs.T @ P @ Bs, Bs.T @ P @ As)[0]
    # steady-state Kalman filter of the same model: process noise on the input, measurement
    # noise small on positions and angles and large on the rates. The rates carry the
    # structure's fast modes (girder bending at 5-9 rad/s); fed back directly they are
    # destabilized through the flexible girder (closed-loop growth 0.1-1.7 1/s on the
    # baseline), weighted down they are not.
    Qn = np.outer(bd, bd)
    Qn += 1e-6 * np.trace(Qn) / n * np.eye(n)   # every mode a little: a unique solution
    Rn = np.diag(MEASUREMENT_NOISE)
    Pn = scipy.linalg.solve_discrete_are(Ad.T, model.C.T, Qn, Rn)
    L = Pn @ model.C.T @ np.linalg.inv(model.C @ Pn @ model.C.T + Rn)
    # a unit displacement at rest: A x = 0 with position 1
    target = np.linalg.lstsq(np.vstack([model.A, model.C[:1]]),
                             np.concatenate([np.zeros(n), [1.0]]), rcond=None)[0]
    return LqrDesign(K, Ad, bd, model.C, L, target)


def closed_loop_eigenvalues(controller: "AxisController", plant: AxisModel) -> np.ndarray:
    """Eigenvalues (continuous, 1/s: log(z)/h) of an LQR axis controller in the loop with a
    linear plant (e.g. an elastic crane's axis model), in the Jacobi timing of the module
    doc: state (x_k, u_k, u_k-1, estimate_k-1), x_k+1 = Ad x_k + bd u_k, u_k+1 = -Kx e_k -
    Ku u_k with the estimate e_k = Af e_k-1 + bf u_k-1 + L (C x_k)."""
    h = controller.h
    Ad, bd = discretize(plant.A, plant.b, h)
    N, m = Ad.shape[0], controller._n
    Af, bf, L = (controller._M[:m, :m], controller._M[:m, m], controller._M[:m, m + 2:])
    estimate = np.zeros((m, N + 2 + m))        # e_k as a function of the current state
    estimate[:, :N] = L @ plant.C
    estimate[:, N + 1] = bf
    estimate[:, N + 2:] = Af
    S = np.zeros((N + 2 + m, N + 2 + m))
    S[:N, :N], S[:N, N] = Ad, bd
    S[N] = -controller._Kx @ estimate
    S[N, N] -= controller._Ku
    S[N + 1, N] = 1.0
    S[N + 2:] = estimate
    with np.errstate(divide="ignore", invalid="ignore"):   # z = 0 (a pure delay): -inf
        return np.log(np.linalg.eigvals(S).astype(complex)) / h


def zvd_shaper(omega: float, zeta: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and delays (in steps of h) of the ZVD shaper of a mode omega (rad/s),
    zeta: 1, 2K, K^2 over (1 + K)^2, K = exp(-zeta pi / sqrt(1 - zeta^2)), at 0, T/2, T with
    T the damped period (rounded to whole steps)."""
    Kz = math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    amplitudes = np.array([1.0, 2 * Kz, Kz ** 2]) / (1 + Kz) ** 2
    half = math.pi / (omega * math.sqrt(1 - zeta ** 2))
    return amplitudes, np.array([0, round(half / h), round(2 * half / h)])


def move_steps(distance: float, a_max: float, v_max: float, h: float,
               a_final: float | None = None, t_final: float = 0.0) -> np.ndarray:
    """Accelerations, one per step of h, of a rest-to-rest move of ``distance`` (m) with
    |a| <= a_max and |v| <= v_max: accelerate at a_max, cruise, brake at a_max and, over the
    last t_final (s), at a_final <= a_max (a gentle final approach; none by default: the
    trapezoid). Each step's value is the mean over the step of that continuous profile, so
    the limits hold and the speeds on the grid are the profile's; its peak speed (a short
    move) or the cruise's length is found (Brent's method) so that the move, under a
    zero-order hold, ends exactly at the distance."""
    D = abs(distance)
    if D == 0:
        return np.zeros(0)
    a_f = a_max if a_final is None else min(a_final, a_max)

    def steps(peak, cruise):
        v_f = min(peak, a_f * t_final)
        t = np.cumsum([0.0, peak / a_max, cruise, (peak - v_f) / a_max, v_f / a_f])
        grid = np.minimum(np.arange(math.ceil(t[-1] / h - 1e-9) + 1) * h, t[-1])
        a = np.clip(np.diff(np.interp(grid, t, [0.0, peak, peak, v_f, 0.0])) / h, -a_max, a_max)
        v = h * np.cumsum(a)                    # clipped: round-off never exceeds a_max
        return a, h * np.sum(v) - 0.5 * h * h * np.sum(a)   # distance under a zero-order hold

    def solve(f, hi):                        # f(x) = D on [0, hi], f increasing
        return scipy.optimize.brentq(lambda x: f(x) - D, 0.0, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)

    if steps(v_max, 0.0)[1] >= D:           # a short move: no cruise, a lower peak speed
        peak, cruise = solve(lambda x: steps(x, 0.0)[1], v_max), 0.0
    else:
        peak, cruise = v_max, solve(lambda x: steps(v_max, x)[1], D / v_max + 1.0)
    return math.copysign(1.0, distance) * steps(peak, cruise)[0]


def shaped_move(distance: float, a_max: float, v_max: float, h: float, shaper, band: float) -> np.ndarray:
    """The zvd mode's command (module doc): the shaper (amplitudes, delays in steps of h;
    zvd_shaper) applied to a base move at a_max, v_max with a gentle final phase. Over the
    shaped command's last T/2 (the shaper's last delay step) only the last impulse's copy
    of the base acts; the base's final phase, as long, brakes so that the shaped command
    brakes there at the constant x = 2 band / (T/2)^2 that covers exactly the positioning
    band: the drive enters the band as that phase begins. tau before the end the drive is
    x tau^2/2 from its target and the cargo, a pendulum of frequency omega = pi/(T/2) that
    leans a/g under a steady acceleration a, leans (x/g)(1 - cos omega tau), ending at rest
    with the shaped move: 2x/g when the drive enters the band (the least lean there of a
    constant final deceleration within T/2), nothing at the end."""
    amp, delay = shaper
    t_final = (delay[-1] - delay[-2]) * h
    x = 2 * band / t_final ** 2
    base = move_steps(distance, a_max, v_max, h, x / amp[-1], t_final)
    shaped = np.zeros(base.size + delay[-1] if base.size else 0)
    for a, d in zip(amp, delay):
        shaped[d:d + base.size] += a * base
    return shaped


# --------------------------------------------------------------------------- controller

def _powers(row: np.ndarray, A: np.ndarray, n: int) -> np.ndarray:
    """row A^k for k = 0 .. n-1 (rows), by doubling: log2(n) matrix products."""
    R = np.empty((n, row.size))
    R[0], P, filled = row, A, 1             # P = A^filled
    while filled < n:
        m = min(filled, n - filled)
        R[filled:filled + m] = R[:m] @ P
        filled += m
        P = P @ P
    return R


class AxisController:
    """One axis: its design, its planned move and its state in time (module doc). Step k
    reads the crane at t_k; the crane applies u_k (the previous output) over [t_k, t_k+1]
    and the new output w = u_k+1 over the next step. The per-step law of both axes is
    Controller.bind's; everything else is prepared here when the move is planned."""

    def __init__(self, axis: Axis, mode: str, model: AxisModel, h: float, a_max: float,
                 v_max: float, tuning: Tuning):
        self.axis, self.mode, self.model, self.h = axis, mode, model, h
        self.a_max, self.v_max, self.tuning = a_max, v_max, tuning
        self.plan = None           # accelerations, plan[k] the output of step k
        self.target = None
        self.u = self.u_prev = 0.0  # u_k (in flight) and u_k-1
        self.k = 0
        if mode != "trapezoid":
            self._shaper = zvd_shaper(model.swing_omega, tuning.zvd_zeta, h)
        if mode == "lqr":
            d = self.lqr = lqr_design(model, h, tuning)
            Kx, self._Ku = d.K[:-1], float(d.K[-1])
            self._Kx = Kx
            # current estimator x_k = (I - LC)(Ad x_k-1 + bd u_k-1) + L (y_k - y0), and the
            # feedback Kx x_k, as one product M z with z = (x_k-1, u_k-1, 1, y_k)
            n = len(Kx)
            IL = np.eye(n) - d.L @ model.C
            M = np.column_stack([IL @ d.Ad, IL @ d.bd, -d.L @ model.y0, d.L])
            self._M = np.vstack([M, Kx @ M])
            self._n = n

    def first_estimate(self, y: np.ndarray) -> np.ndarray:
        """The state from the measured outputs y (Axis.measured) alone, by least squares."""
        return np.linalg.lstsq(self.lqr.C, y - self.model.y0, rcond=None)[0]

    def _start(self, position, target):
        """Plan the move from the measured position to the target (a move from rest)."""
        self.start, self.target = position, target
        distance, h = target - position, self.h
        if self.mode == "trapezoid":
            plan = move_steps(distance, self.a_max, self.v_max, h)
        else:
            f = self.tuning.reference if self.mode == "lqr" else 1.0
            plan = shaped_move(distance, f * self.a_max, f * self.v_max, h, self._shaper, self.tuning.band)
        self.plan = plan.tolist()
        if self.mode == "lqr":
            # the reference state at t_k, the design model's response to the plan: the crane
            # has applied plan[j - 1] over [t_j, t_j+1] (one step in flight, module doc); its
            # feedback term Kx x_ref, and after the plan the state at rest on the target
            d = self.lqr
            applied = np.concatenate([[0.0], plan])
            R = _powers(self._Kx, d.Ad, applied.size + 1)        # Kx Ad^k
            response = np.convolve(R[:-1] @ d.bd, applied)[:applied.size]
            feed = R @ (d.target * (self.start - self.model.y0[0]))
            feed[1:] += response
            self._feed = [*feed.tolist(), float(self._Kx @ d.target) * (target - self.model.y0[0])]
        self.k = 0

    def command(self, position: float, speed: float, target: float, feedback: float = 0.0) -> float:
        """The next output (m/s2) from the measured position and speed at t_k and, for lqr,
        the feedback Kx x_k of the state estimate."""
        if self.plan is None or target != self.target:
            self._start(position, target)
        k = self.k
        plan, n = self.plan, len(self.plan)
        w = plan[k] if k < n else 0.0
        if self.mode == "lqr":
            feed = self._feed[k] if k < len(self._feed) else self._feed[-1]
            u_ref = plan[k - 1] if 0 < k <= n else 0.0
            w += feed - feedback - self._Ku * (self.u - u_ref)
        self.k = k + 1
        # limits: |w| <= a_max and the speed at the end of the step w acts in within v_max
        h = self.h
        v_next = speed + h * self.u
        lo = max(-self.a_max, (-self.v_max - v_next) / h)
        hi = min(self.a_max, (self.v_max - v_next) / h)
        w = min(max(w, lo), hi) if lo <= hi else (lo if v_next < 0 else hi)
        self.u_prev, self.u = self.u, w
        return w


class Controller:
    """Both axes: the design model from the design parameters, one AxisController each."""

    def __init__(self, mode: str, design: Parameters, h: float, limits: dict, tuning: Tuning):
        lin = linearize(design)
        self.axes = [AxisController(axis, mode, axis_model(lin, axis), h, limits[axis.limit_a],
                                    limits[axis.limit_v], tuning) for axis in AXES]
        self._names = None

    def bind(self, names, outputs):
        """The per-step law on a vector of values named by names: a function values -> the
        commands named by outputs (crane input names, m/s2), the FMU's per-step call. The
        estimators of the lqr axes are one product M z of their stacked matrices, z =
        (x_k-1 of each, u_k-1 of each, 1, the span of values holding every measurement and
        target), so that a step costs one slice copy, one numpy product and a few float
        operations per axis (numpy's gathers cost more than all of these). One law per
        controller: the axes keep its state."""
        index = {n: i for i, n in enumerate(names)}
        axes = self.axes
        source = [next(i for i, c in enumerate(axes) if name in c.axis.inputs) for name in outputs]
        read = [index[n] for c in axes for n in (*c.axis.measured, c.axis.target)]
        lo, hi = min(read), max(read) + 1
        scalars = [(index[c.axis.position] - lo, index[c.axis.speed] - lo, index[c.axis.target] - lo) for c in axes]
        lqr = [c for c in axes if c.mode == "lqr"]
        x_at = np.cumsum([0, *(c._n for c in lqr)])    # each lqr axis's x in z
        S, q = x_at[-1], len(lqr)
        z = np.zeros(S + q + 1 + hi - lo)
        z[S + q] = 1.0
        y = z[S + q + 1:]                               # values[lo:hi]
        M = np.zeros((S + q, z.size))
        measured = []
        for i, c in enumerate(lqr):
            measured.append([index[n] - lo for n in c.axis.measured])
            rows = np.r_[x_at[i]:x_at[i + 1], S + i]
            cols = np.r_[x_at[i]:x_at[i + 1], S + i, S + q, np.add(measured[-1], S + q + 1)]
            M[np.ix_(rows, cols)] = c._M
        slot = [lqr.index(c) if c in lqr else None for c in axes]
        first = [True]

        def step(values):
            y[:] = values[lo:hi]
            feedback = ()
            if lqr and first:          # the first estimate: least squares from y alone
                for i, c in enumerate(lqr):
                    z[x_at[i]:x_at[i + 1]] = c.first_estimate(y[measured[i]])
                feedback = [float(c._Kx @ z[x_at[i]:x_at[i + 1]]) for i, c in enumerate(lqr)]
                first.clear()
            elif lqr:
                for i, c in enumerate(lqr):
                    z[S + i] = c.u_prev
                r = M.dot(z)
                z[:S] = r[:S]
                feedback = r[S:].tolist()
            v = y.tolist()
            a = [c.command(v[p], v[s], v[t], 0.0 if j is None else feedback[j])
                 for c, (p, s, t), j in zip(axes, scalars, slot)]
            return [a[i] for i in source]
        return step

    def step(self, measured: dict, targets: dict) -> dict:
        """Crane inputs (girder.a, trolley1.a, trolley2.a) from the crane's outputs (by name)."""
        if self._names is None:
            self._names = [*dict.fromkeys(n for c in self.axes for n in (*c.axis.measured, c.axis.target))]
            self._outputs = [n for c in self.axes for n in c.axis.inputs]
            self._law = self.bind(self._names, self._outputs)
        given = {**measured, **targets}
        values = np.array([float(given[n]) for n in self._names])
        return dict(zip(self._outputs, self._law(values)))
