"""Small vibrations about the static equilibrium: natural frequencies and mode shapes.

The stiffness is the derivative of the static generalized force (including the constraint
force's geometric stiffness), taken by central differences of the kernel's equations; the
motion is restricted to the constraint's tangent space Phi_q dq = 0.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .equilibrium import equilibrium
from .model import Equations
from .parameters import Parameters


def natural_frequencies(params: Parameters, h: float = 1e-7):
    """Angular frequencies (rad/s, ascending) and mode shapes (columns, in q) at equilibrium."""
    eq = Equations(params.validate())
    q0 = equilibrium(eq)
    pos = (params.Y0, params.X1_0, params.X2_0)
    Mm, f0, Phiq0, _ = eq.static(q0, pos)
    lam = np.linalg.lstsq(Phiq0[:, None], f0, rcond=None)[0][0]

    def g(q):
        _, f, Phiq, _ = eq.static(q, pos)
        return f - lam * Phiq

    n = eq.n
    K = np.empty((n, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        K[:, i] = -(g(q0 + dq) - g(q0 - dq)) / (2 * h)
    K = (K + K.T) / 2
    T = scipy.linalg.null_space(Phiq0[None, :])
    w2, V = scipy.linalg.eigh(T.T @ K @ T, T.T @ Mm @ T)
    return np.sqrt(np.clip(w2, 0, None)), T @ V
