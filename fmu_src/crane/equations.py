"""The equations prepared once per parameter set: mode shapes and their integrals.

The girder's Ritz functions are the bare beam's eigenmodes sin(i pi x / L) (spec §2); the
rope's are phi_1(eta) = eta and phi_j(eta) = sin((j-1) pi eta), eta = s / l. A rope point is
a combination of the arc-length basis {1, phi_1..phi_M, s}; every mass integral of the rope
(and of its trolley and lug) is the Gram matrix of that basis, computed here by
Gauss-Legendre quadrature (exact to round-off for these functions), and handed to the
kernel, which never integrates anything itself.
"""
from __future__ import annotations

import math

import numpy as np

from . import native
from .parameters import Parameters

_GL_X, _GL_W = np.polynomial.legendre.leggauss(96)


def rope_shapes(eta: np.ndarray, M: int) -> tuple[np.ndarray, np.ndarray]:
    """phi_j(eta) and d phi_j / d eta for j = 1..M, shape (M, len(eta))."""
    eta = np.asarray(eta, dtype=float)
    phi = np.empty((M, eta.size))
    dphi = np.empty((M, eta.size))
    if M:
        phi[0], dphi[0] = eta, 1.0
    for j in range(1, M):
        phi[j] = np.sin(j * math.pi * eta)
        dphi[j] = j * math.pi * np.cos(j * math.pi * eta)
    return phi, dphi


def _integrate(f: np.ndarray, length: float) -> np.ndarray:
    """int_0^length of samples f(..., s_k) taken at the quadrature nodes."""
    return f @ (_GL_W * length / 2)


def _rope(p: Parameters, k: int) -> native.Rope:
    length = (p.l1, p.l2)[k]
    EA = (p.EA1, p.EA2)[k]
    m_trolley = (p.m1, p.m2)[k]
    M = p.n_rope
    s = (_GL_X + 1) * length / 2
    phi, dphi_eta = rope_shapes(s / length, M)
    dphi = dphi_eta / length
    basis = np.vstack([np.ones_like(s), phi, s])             # {1, phi_1..phi_M, s}
    W = p.mu_r * _integrate(basis[:, None, :] * basis[None, :, :], length)
    wg = p.mu_r * _integrate(basis, length)
    W[0, 0] += m_trolley
    wg[0] += m_trolley
    phi_end, _ = rope_shapes(np.array([1.0]), M)
    _, dphi0 = rope_shapes(np.array([0.0]), M)
    F_static = p.mp * p.g / 2
    tension = F_static + p.mu_r * p.g * (length - s)          # static tension P(s)
    bounce = math.sqrt(EA / (length * (p.mp / 2 + p.mu_r * length / 3)))

    r = native.Rope()
    r.l = length
    nb = M + 2
    Wfull = np.zeros((native.MAXB, native.MAXB))
    Wfull[:nb, :nb] = W
    r.W[:] = Wfull.ravel()
    r.wg[:nb] = wg
    r.fend[:nb] = np.concatenate([[1.0], phi_end[:, 0], [length]])
    if M:
        K = np.zeros((native.MAXM, native.MAXM))
        K[:M, :M] = EA * _integrate(dphi[:, None, :] * dphi[None, :, :], length)
        r.K[:] = K.ravel()
        r.F[:M] = _integrate(tension * dphi, length)
        r.EAdphi0[:M] = EA * dphi0[:, 0] / length
    r.tau = 2 * p.zeta_rope / bounce
    r.P0 = F_static + p.mu_r * p.g * length
    r.mu_r = p.mu_r
    return r


def prepare(p: Parameters, rtol: float, atol: float, h_max: float,
            max_steps: int = 10_000_000) -> native.Model:
    """Everything the kernel needs for parameter set p (validated by the caller)."""
    m = native.Model()
    N, M = p.n_girder, p.n_rope
    m.N, m.M, m.n, m.nb = N, M, p.n_coordinates, M + 2
    m.L, m.g, m.mp, m.d = p.L, p.g, p.mp, p.d
    a, b = p.mp / 4, p.J / p.d**2
    m.C[:] = [a + b, a - b, a - b, a + b]
    m.mgir, m.mu = p.mu * p.L / 2, p.mu
    for i in range(N):
        kw = (i + 1) * math.pi / p.L
        m.Ka[i] = p.EI_w * kw**4 * p.L / 2
        m.Kb[i] = p.EI_v * kw**4 * p.L / 2
        m.Da[i] = 2 * p.zeta_girder * kw**2 * math.sqrt(p.EI_w / p.mu) * m.mgir
        m.Db[i] = 2 * p.zeta_girder * kw**2 * math.sqrt(p.EI_v / p.mu) * m.mgir
        m.ints[i] = p.L * (1 - math.cos((i + 1) * math.pi)) / ((i + 1) * math.pi)
        m.sin_mid[i] = math.sin((i + 1) * math.pi / 2)
    m.rope[0] = _rope(p, 0)
    m.rope[1] = _rope(p, 1)
    m.rtol, m.atol, m.h_max, m.max_steps = rtol, atol, h_max, max_steps
    m.theta_max = 1.5
    return m


def bare_girder_frequencies(p: Parameters) -> np.ndarray:
    """Bare-beam eigenfrequencies (rad/s) of the N vertical modes."""
    i = np.arange(1, p.n_girder + 1)
    return (i * math.pi / p.L) ** 2 * math.sqrt(p.EI_w / p.mu)
