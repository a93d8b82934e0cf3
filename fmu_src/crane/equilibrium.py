"""Initial coordinates (spec §6): static equilibrium or undeformed, both on Phi = 0.

The given swing angles thetaX1, thetaY1, thetaY2 are held (as by a fixture released at
t = 0); thetaX2 is the one that satisfies the lug-distance constraint. In "equilibrium" the
elastic coordinates and thetaX2 are in static equilibrium together with the constraint
force; in "undeformed" the elastic coordinates are zero.
"""
from __future__ import annotations

import numpy as np

from .parameters import ParameterError


def _coordinates(eq, z_elastic, theta_x2):
    p = eq.params
    return np.concatenate([z_elastic, [p.theta_x1, p.theta_y1, theta_x2, p.theta_y2]])


def _drives(p):
    return (p.Y0, p.X1_0, p.X2_0)


def _no_hang(p, why):
    return ParameterError("cargo.d", p.d, f"a lug spacing with which the cargo can hang from "
                                          f"both ropes at the initial angles ({why})")


def undeformed(eq) -> np.ndarray:
    p = eq.params
    ne = eq.n - 4
    ix2 = ne + 2
    q = _coordinates(eq, np.zeros(ne), p.theta_x2)
    for _ in range(60):
        _, _, Phiq, Phi = eq.static(q, _drives(p))
        if abs(Phi) <= 1e-15 * p.d**2:
            return q
        if Phiq[ix2] == 0:
            raise _no_hang(p, "the constraint does not depend on thetaX2")
        step = Phi / Phiq[ix2]
        q[ix2] -= np.clip(step, -0.2, 0.2)
        if abs(q[ix2]) > 1.4:
            break
    raise _no_hang(p, "no thetaX2 satisfies |p2 - p1| = d")


def equilibrium(eq) -> np.ndarray:
    """Newton on [elastic coordinates, thetaX2, lambda] from the undeformed state."""
    p = eq.params
    ne = eq.n - 4
    ix2 = ne + 2
    free = list(range(ne)) + [ix2]
    q = undeformed(eq)
    lam = 0.0

    def residual(q, lam):
        _, f, Phiq, Phi = eq.static(q, _drives(p))
        return np.concatenate([f[free] - lam * Phiq[free], [Phi / p.d**2]]), Phiq

    r, Phiq = residual(q, lam)
    scale = p.g * (p.mp + p.m1 + p.m2)
    for _ in range(50):
        J = np.empty((len(free) + 1, len(free) + 1))
        for col, i in enumerate(free):
            h = 1e-7
            qp, qm = q.copy(), q.copy()
            qp[i] += h
            qm[i] -= h
            J[:, col] = (residual(qp, lam)[0] - residual(qm, lam)[0]) / (2 * h)
        J[:, -1] = np.concatenate([-Phiq[free], [0.0]])
        dz = np.linalg.solve(J, -r)
        q[free] += dz[:-1]
        lam += dz[-1]
        r, Phiq = residual(q, lam)
        if np.max(np.abs(r[:-1])) < 1e-12 * scale and abs(r[-1]) < 1e-15:
            return q
    raise _no_hang(p, "the static solve did not converge")


def initial_coordinates(eq) -> np.ndarray:
    return equilibrium(eq) if eq.params.equilibrium else undeformed(eq)
