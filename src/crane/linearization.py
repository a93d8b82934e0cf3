"""The crane linearized about its static equilibrium: state space (A, B, C, D) and modes.

The coordinates q are not independent: the lug-distance constraint Phi(q, p) = 0 ties them
to each other and to the drive positions p = (Y, X1, X2). A small motion about the
equilibrium q0 is written in independent coordinates z on the constraint's tangent space,

    dq = T z + G dp,    T = null space of Phi_q (orthonormal),  G = -pinv(Phi_q) Phi_p,

so that Phi_q dq + Phi_p dp = 0 for every z and dp (G is normal to T: z = T' dq). The state
is x = (z, z', dp, dp') and the inputs are the drive accelerations u = (Y'', X1'', X2'').

Every matrix comes from the model's own equations (``Equations.static``: mass matrix,
generalized force, constraint), never from a second model: the stiffness K is the
derivative of f - lambda0 Phi_q' (including the constraint force's geometric stiffness),
the damping and the input matrices the derivatives of f in the velocities and the drive
accelerations, and the constraint's acceleration term Phi_p p'' enters through G. The
reduced equations are T'MT z'' + T'CT z' + T'KT z = (forces of dp, dp', u). The outputs
are the FMU's outputs (``Equations.outputs``), linearized the same way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .model import Equations
from .outputs import INPUT_NAMES, OUTPUT_NAMES
from .parameters import Parameters

DRIVE_NAMES = ("girder.y", "trolley1.x", "trolley2.x")   # the drive positions p, outputs too
_STEP = 1e-4        # finite-difference step (m or rad) of the Richardson-extrapolated derivative


@dataclass(frozen=True)
class Linearization:
    """x' = A x + B u, y = C x + D u about the equilibrium (deviations from it), SI units.

    x = (z, z', dp, dp') with z the independent coordinates (n - 1 of them, q = q0 + T z +
    G dp), u the drive accelerations (m/s2, ``input_names``), y the FMU's outputs
    (``output_names``) minus their equilibrium values ``y0``. ``omega`` (rad/s, ascending)
    and ``zeta`` are the natural frequencies and damping ratios of the mechanical part (the
    eigenvalues of its block of A, one of each conjugate pair; the drives add 6 eigenvalues
    at zero); a real eigenvalue (an overdamped motion, e.g. a higher rope mode with
    Kelvin-Voigt damping) appears with zeta = 1 and omega its decay rate. ``modes`` are the
    undamped mode shapes in q (columns)."""

    params: Parameters
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    q0: np.ndarray
    y0: np.ndarray
    T: np.ndarray
    G: np.ndarray
    mass: np.ndarray        # T'MT
    stiffness: np.ndarray   # T'KT
    damping: np.ndarray     # T'CT
    eigenvalues: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    modes: np.ndarray
    input_names: tuple = INPUT_NAMES
    output_names: tuple = OUTPUT_NAMES

    @property
    def n_independent(self) -> int:
        return self.T.shape[1]

    @property
    def state_names(self) -> tuple:
        k = self.n_independent
        return (tuple(f"z{i + 1}" for i in range(k)) + tuple(f"z{i + 1}.rate" for i in range(k))
                + DRIVE_NAMES + tuple(f"{name}.rate" for name in DRIVE_NAMES))

    def output(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """The row of C and of D of the output ``name``."""
        i = self.output_names.index(name)
        return self.C[i], self.D[i]


def derivative(fun, x0, step=_STEP) -> np.ndarray:
    """Jacobian of fun (vector -> vector) at x0: central differences, Richardson-extrapolated
    (error O(step^4) plus round-off ~1e-16/step relative), one column per component of x0."""
    x0 = np.asarray(x0, dtype=float)
    columns = []
    for i in range(x0.size):
        e = np.zeros(x0.size)
        e[i] = 1.0

        def central(h):
            return (np.asarray(fun(x0 + h * e)) - np.asarray(fun(x0 - h * e))) / (2 * h)
        columns.append((4 * central(step / 2) - central(step)) / 3)
    return np.column_stack(columns)


def _static_force(eq: Equations, lam: float, n: int):
    """f - lam Phi_q' as a function of (q, p), at rest: its negative derivative is K."""
    def g(qp):
        _, f, Phiq, _ = eq.static(qp[:n], qp[n:])
        return f - lam * Phiq
    return g


def linearize(params: Parameters) -> Linearization:
    """The crane linearized about its static equilibrium with the drives at rest at their
    initial positions (``girder.y0``, ``trolley1.x0``, ``trolley2.x0``); any N, M. The initial
    swing angles and ``init.equilibrium`` of params are ignored (the equilibrium hangs
    freely)."""
    params = params.replace(theta_x1=0.0, theta_y1=0.0, theta_x2=0.0, theta_y2=0.0,
                            equilibrium=True).validate()
    eq = Equations(params)
    n = eq.n
    pos = np.array([params.Y0, params.X1_0, params.X2_0])
    q0, lam = eq.free_equilibrium()   # the C core's static solve, no angle held
    Mm, _, Phiq, _ = eq.static(q0, pos)

    # constraint: Phi_q dq + Phi_p dp = 0
    Phip = derivative(lambda x: [eq.static(q0, x)[3]], pos)[0]
    T = scipy.linalg.null_space(Phiq[None, :])
    G = -np.outer(Phiq, Phip) / (Phiq @ Phiq)

    # forces: stiffness in (q, p) at rest; velocity and acceleration terms (f is quadratic in
    # the velocities and linear in the accelerations, so the differences are exact up to
    # round-off)
    Kqp = -derivative(_static_force(eq, lam, n), np.concatenate([q0, pos]))
    Kq, Kp = Kqp[:, :n], Kqp[:, n:]
    zero3 = np.zeros(3)
    Cq = -derivative(lambda v: eq.static(q0, pos, qd=v)[1], np.zeros(n))
    Cv = -derivative(lambda v: eq.static(q0, pos, vel=v)[1], zero3)
    Fa = derivative(lambda a: eq.static(q0, pos, acc=a)[1], zero3)

    Mr, Kr, Cr = T.T @ Mm @ T, T.T @ Kq @ T, T.T @ Cq @ T
    Kr, Mr = (Kr + Kr.T) / 2, (Mr + Mr.T) / 2
    k = T.shape[1]
    inv = np.linalg.inv(Mr)
    A = np.zeros((2 * k + 6, 2 * k + 6))
    B = np.zeros((2 * k + 6, 3))
    A[:k, k:2 * k] = np.eye(k)
    A[k:2 * k, :k] = -inv @ Kr
    A[k:2 * k, k:2 * k] = -inv @ Cr
    A[k:2 * k, 2 * k:2 * k + 3] = -inv @ T.T @ (Kq @ G + Kp)
    A[k:2 * k, 2 * k + 3:] = -inv @ T.T @ (Cq @ G + Cv)
    A[2 * k:2 * k + 3, 2 * k + 3:] = np.eye(3)
    B[k:2 * k] = inv @ T.T @ (Fa - Mm @ G)
    B[2 * k + 3:] = np.eye(3)

    C, D, y0 = _outputs(eq, q0, pos, T, G)
    eigenvalues, omega, zeta, modes = _modes(A[:2 * k, :2 * k], Mr, Kr, T)
    return Linearization(params, A, B, C, D, q0, y0, T, G, Mr, Kr, Cr, eigenvalues, omega, zeta,
                         modes)


def _outputs(eq, q0, pos, T, G):
    """C, D and the equilibrium outputs y0: derivatives of Equations.outputs."""
    k = T.shape[1]

    def y(x):   # x = (z, z', dp, dp', u)
        z, zd, dp, dv, u = np.split(x, [k, 2 * k, 2 * k + 3, 2 * k + 6])
        q, qd = q0 + T @ z + G @ dp, T @ zd + G @ dv
        p, v = pos + dp, dv
        drives = (p[0], v[0], p[1], v[1], p[2], v[2])
        return np.array(list(eq.outputs(q, qd, drives, u).values()))

    x0 = np.zeros(2 * k + 9)
    CD = derivative(y, x0)
    return CD[:, :2 * k + 6], CD[:, 2 * k + 6:], y(x0)


def _modes(A_mech, Mr, Kr, T):
    """Eigenvalues of the mechanical block, their natural frequencies and damping ratios
    (ascending in frequency, one per conjugate pair), and the undamped mode shapes in q."""
    lam = np.linalg.eigvals(A_mech)
    lam = lam[lam.imag >= 0]        # one of each conjugate pair (and any real ones)
    order = np.argsort(np.abs(lam))
    lam = lam[order]
    omega = np.abs(lam)
    zeta = np.where(omega > 0, -lam.real / np.where(omega > 0, omega, 1.0), 0.0)
    _, V = scipy.linalg.eigh(Kr, Mr)
    return lam, omega, zeta, T @ V

