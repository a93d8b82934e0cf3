"""An independent check of the kernel's equations of motion.

The reference is derived here from scratch with sympy, from the model's definition only:

* positions: girder point r_b(x) = (x, Y + v, w), trolley c_k = (X_k, Y + v(X_k), w(X_k)),
  rope point r_k(s) = c_k + (s + u_k(s)) e_k, lug p_k = r_k(l_k), cargo centre (p1 + p2)/2;
* velocities as total time derivatives of those positions (drives Y(t), X_k(t) included);
* energies T and U, the rope and girder integrals integrated symbolically in s and x
  (each monomial in s, sin(j pi s/l), cos(j pi s/l) by sympy.integrate, exactly);
* Lagrange's equations  d/dt dT/dqd - dT/dq + dU/dq + Phi_q^T lambda = Q  with the
  damping forces Q = -dR/dqd of a Rayleigh function (modal girder damping, Kelvin-Voigt rope);
* the exact constraint Phi = |p2 - p1|^2 - d^2, in index-1 form Phi'' = 0.

Nothing here uses the kernel's formulation (no arc-length basis, no Kane/Jacobian terms).
For speed the expressions live in a sparse polynomial ring (sympy.polys.rings, float
coefficients) whose generators are the elastic coordinates, the sines and cosines of the
angles and of the mode shapes at the trolleys, the velocities and the drives; partial
derivatives with respect to an angle use d/dθ = cos θ ∂/∂(sin θ) - sin θ ∂/∂(cos θ).
The result is evaluated by numpy on its monomials (deriving all cases takes ~3 s, where
sympy expressions + lambdify took over a minute).
The kernel is compared against this reference at random states for small mode counts:
the mass matrix, the generalized force, the constraint, q'' and lambda, and the energy.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
import scipy.sparse
import sympy as sp
from sympy.polys.domains import RR
from sympy.polys.rings import ring

from crane import Parameters
from crane.model import Equations

RTOL = 1e-9

# Parameters the reference is derived for (its cache key), and the drive signals.
PARAM_NAMES = ("L", "mu", "EI_w", "EI_v", "zeta_girder", "m1", "m2", "l1", "l2", "mu_r",
               "EA1", "EA2", "zeta_rope", "mp", "d", "J", "g")
DRIVE_NAMES = ("Y", "Yd", "Ydd", "X1", "X1d", "X1dd", "X2", "X2d", "X2dd")


class _Poly:
    """Polynomials in the state (coordinates, sines and cosines of the angles and of the
    trolley positions' mode shapes, velocities, drives) with real coefficients: a sparse
    polynomial ring, in which differentiation and expansion are fast."""

    def __init__(self, names):
        self.R, *gens = ring(names, RR)
        self.g = dict(zip(names, gens))
        self.names = list(names)
        self.index = {nm: i for i, nm in enumerate(names)}

    def integrate(self, p, var, funcs, upper, cache):
        """Integral over var in [0, upper] of p, in which the generators var and funcs
        (name -> sympy expression in var) are functions of var; exact, term by term."""
        cols = [self.index[var]] + [self.index[nm] for nm in funcs]
        exprs = [sp.Symbol(var)] + list(funcs.values())
        out = {}
        for monom, coeff in p.terms():
            key = tuple(monom[c] for c in cols)
            ck = (key, tuple(exprs), upper)
            if ck not in cache:
                integrand = sp.Mul(*[e ** k for e, k in zip(exprs, key)])
                cache[ck] = float(sp.integrate(integrand, (sp.Symbol(var), 0, upper)))
            value = cache[ck]
            if value == 0.0:
                continue
            m = list(monom)
            for c in cols:
                m[c] = 0
            m = tuple(m)
            out[m] = out.get(m, 0.0) + float(coeff) * value
        return self.R.from_dict(out) if out else self.R.zero


@functools.lru_cache(maxsize=None)
def reference(N: int, M: int, params_key: tuple):
    """Derive the equations for N girder modes per plane, M axial modes per rope and the
    parameters params_key (the values of PARAM_NAMES).

    Returns a numeric function ref(q, qd, drives) -> dict of M, f, Phi, Phiq, Phid,
    gamma (Phi'' = Phiq qdd + gamma), E = T + U, T, R (the Rayleigh function).
    """
    P = dict(zip(PARAM_NAMES, params_key))
    ex = {k: sp.Rational(repr(float(v))) for k, v in P.items()}   # exact, for the integrals
    L, mu, g = P["L"], P["mu"], P["g"]
    pi = np.pi

    qn = ([f"a{i}" for i in range(1, N + 1)] + [f"b{i}" for i in range(1, N + 1)]
          + [f"c1_{j}" for j in range(1, M + 1)] + [f"c2_{j}" for j in range(1, M + 1)])
    angles = ["tx1", "ty1", "tx2", "ty2"]
    n = len(qn) + 4
    trig = [f"{f}{t}" for t in angles for f in ("S", "C")]               # sin, cos of angles
    modal = [f"{f}{k}_{i}" for k in (1, 2) for i in range(1, N + 1) for f in ("sig", "kap")]
    vel = [f"{v}_d" for v in qn + angles]
    drv = ["Y", "Yd", "Ydd", "X1", "X1d", "X1dd", "X2", "X2d", "X2dd"]
    aux = (["x"] + [f"sx{i}" for i in range(1, N + 1)]
           + ["s"] + [f"Ss{j}" for j in range(1, M)] + [f"Cs{j}" for j in range(1, M)])
    K = _Poly(qn + trig + modal + vel + drv + aux)
    G = K.g
    zero = K.R.zero

    # time derivatives of the generators, with q'' = 0 (the drives' accelerations kept)
    rates = {}
    for v in qn:
        rates[v] = G[v + "_d"]
    for t in angles:
        rates["S" + t] = G["C" + t] * G[t + "_d"]
        rates["C" + t] = -G["S" + t] * G[t + "_d"]
    for k in (1, 2):
        for i in range(1, N + 1):
            kx = i * pi / L
            rates[f"sig{k}_{i}"] = kx * G[f"kap{k}_{i}"] * G[f"X{k}d"]
            rates[f"kap{k}_{i}"] = -kx * G[f"sig{k}_{i}"] * G[f"X{k}d"]
    for d_ in ("Y", "X1", "X2"):
        rates[d_] = G[d_ + "d"]
        rates[d_ + "d"] = G[d_ + "dd"]

    def D0(p):
        """Total time derivative, without the q'' terms."""
        return sum((p.diff(G[nm]) * r for nm, r in rates.items()), zero)

    def dq(p, i):
        """Partial derivative with respect to coordinate i."""
        if i < len(qn):
            return p.diff(G[qn[i]])
        t = angles[i - len(qn)]
        return p.diff(G["S" + t]) * G["C" + t] - p.diff(G["C" + t]) * G["S" + t]

    def dqd(p, i):
        return p.diff(G[vel[i]])

    def dot(u, v):
        return sum((ui * vi for ui, vi in zip(u, v)), zero)

    def D0vec(u):
        return [D0(ui) for ui in u]

    cache = {}
    a = [G[f"a{i}"] for i in range(1, N + 1)]
    b = [G[f"b{i}"] for i in range(1, N + 1)]

    # girder: material point at fixed x; sx_i = sin(i pi x / L)
    xfun = {f"sx{i}": sp.sin(i * sp.pi * sp.Symbol("x") / ex["L"]) for i in range(1, N + 1)}
    w_x = sum((a[i] * G[f"sx{i + 1}"] for i in range(N)), zero)
    v_x = sum((b[i] * G[f"sx{i + 1}"] for i in range(N)), zero)
    r_b = [G["x"], G["Y"] + v_x, w_x]
    rb_dot = D0vec(r_b)       # sx_i have no rate: x is fixed
    T = 0.5 * mu * K.integrate(dot(rb_dot, rb_dot), "x", xfun, ex["L"], cache)
    # curvatures: d2/dx2 sin(i pi x/L) = -(i pi/L)^2 sin(i pi x/L)
    w_xx = sum((-(((i + 1) * pi / L) ** 2) * a[i] * G[f"sx{i + 1}"] for i in range(N)), zero)
    v_xx = sum((-(((i + 1) * pi / L) ** 2) * b[i] * G[f"sx{i + 1}"] for i in range(N)), zero)
    U = 0.5 * K.integrate(P["EI_v"] * v_xx ** 2 + P["EI_w"] * w_xx ** 2, "x", xfun, ex["L"], cache)

    # Rayleigh function: modal girder damping
    R = zero
    for i in range(N):
        om_w = ((i + 1) * pi / L) ** 2 * np.sqrt(P["EI_w"] / mu)
        om_v = ((i + 1) * pi / L) ** 2 * np.sqrt(P["EI_v"] / mu)
        R += P["zeta_girder"] * (mu * L / 2) * (om_w * G[f"a{i + 1}_d"] ** 2
                                                 + om_v * G[f"b{i + 1}_d"] ** 2)

    lugs = []
    for k in (1, 2):
        m_k, l_k, EA_k = P[f"m{k}"], P[f"l{k}"], P[f"EA{k}"]
        wk = sum((a[i] * G[f"sig{k}_{i + 1}"] for i in range(N)), zero)   # w(X_k)
        vk = sum((b[i] * G[f"sig{k}_{i + 1}"] for i in range(N)), zero)   # v(X_k)
        ck = [G[f"X{k}"], G["Y"] + vk, wk]                                  # trolley k
        ck_dot = D0vec(ck)
        T += 0.5 * m_k * dot(ck_dot, ck_dot)
        U += -g * m_k * wk
        tx, ty = f"tx{k}", f"ty{k}"
        e = [G["S" + tx] * G["C" + ty], G["S" + ty], G["C" + tx] * G["C" + ty]]
        # rope: u_k(s) = c_k1 s/l_k + sum_j c_kj sin((j-1) pi s/l_k)
        ssym = sp.Symbol("s")
        sfun = {}
        for j in range(1, M):
            sfun[f"Ss{j}"] = sp.sin(j * sp.pi * ssym / ex[f"l{k}"])
            sfun[f"Cs{j}"] = sp.cos(j * sp.pi * ssym / ex[f"l{k}"])
        c = [G[f"c{k}_{j}"] for j in range(1, M + 1)]
        u = zero
        u_s = zero
        if M:
            u = c[0] * G["s"] * (1.0 / l_k) + sum((c[j] * G[f"Ss{j}"] for j in range(1, M)), zero)
            u_s = c[0] * (1.0 / l_k) + sum((c[j] * (j * pi / l_k) * G[f"Cs{j}"]
                                            for j in range(1, M)), zero)
        r = [ck[i] + (G["s"] + u) * e[i] for i in range(3)]
        r_dot = D0vec(r)       # s fixed: a material point of the rope
        T += 0.5 * P["mu_r"] * K.integrate(dot(r_dot, r_dot), "s", sfun, ex[f"l{k}"], cache)
        tension = P["mp"] * g / 2 + P["mu_r"] * g * (l_k - G["s"])        # P_k(s)
        U += K.integrate(tension * u_s + 0.5 * EA_k * u_s ** 2, "s", sfun, ex[f"l{k}"], cache)
        U += -P["mu_r"] * g * K.integrate(r[2], "s", sfun, ex[f"l{k}"], cache)
        # Kelvin-Voigt: axial force EA (u_s + tau u_s,t): R = 1/2 tau EA int u_s,t^2 ds
        om_b = np.sqrt(EA_k / (l_k * (P["mp"] / 2 + P["mu_r"] * l_k / 3)))
        tau = 2 * P["zeta_rope"] / om_b
        us_dot = D0(u_s)
        R += 0.5 * tau * EA_k * K.integrate(us_dot ** 2, "s", sfun, ex[f"l{k}"], cache)
        # lifting lug: s = l_k, where the sine modes vanish (u_k(l_k) = c_k1)
        lug_sub = {G["s"]: l_k}
        for j in range(1, M):
            lug_sub[G[f"Ss{j}"]] = 0.0
        lugs.append([ri.subs(list(lug_sub.items())) if lug_sub else ri for ri in r])

    p1, p2 = lugs
    rG = [(p1[i] + p2[i]) * 0.5 for i in range(3)]
    rel = [p2[i] - p1[i] for i in range(3)]
    rG_dot, rel_dot = D0vec(rG), D0vec(rel)
    T += 0.5 * P["mp"] * dot(rG_dot, rG_dot) + 0.5 * P["J"] * dot(rel_dot, rel_dot) / P["d"] ** 2
    U += -P["mp"] * g * rG[2]

    # Lagrange: M qdd + Phi_q^T lam = f, f = Q - (d/dt dT/dqd - M qdd) + dT/dq - dU/dq
    mom = [dqd(T, i) for i in range(n)]
    Mm = [dqd(mom[i], j) for i in range(n) for j in range(n)]
    f = [-D0(mom[i]) + dq(T, i) - dq(U, i) - dqd(R, i) for i in range(n)]
    Phi = dot(rel, rel) - P["d"] ** 2
    Phiq = [dq(Phi, i) for i in range(n)]
    Phid = D0(Phi)
    gamma = D0(Phid)
    outs = Mm + f + [Phi] + Phiq + [Phid, gamma, T + U, T, R]

    # numeric evaluation: all outputs as one sparse matrix on their distinct monomials
    monos, rows, cols, vals = {}, [], [], []
    for row, p in enumerate(outs):
        for monom, coeff in p.terms():
            col = monos.setdefault(monom, len(monos))
            rows.append(row)
            cols.append(col)
            vals.append(float(coeff))
    expo = np.array(list(monos), dtype=np.int64).reshape(len(monos), len(K.names))
    used = np.flatnonzero(expo.any(axis=0))
    expo = expo[:, used]
    coef = scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(len(outs), len(monos)))

    def evaluate(qv, qdv, drives):
        qv = np.asarray(qv, float)
        z = dict(zip(qn, qv[:len(qn)]))
        for t, th in zip(angles, qv[len(qn):]):
            z["S" + t], z["C" + t] = np.sin(th), np.cos(th)
        dr = dict(zip(drv, drives))
        for k in (1, 2):
            for i in range(1, N + 1):
                z[f"sig{k}_{i}"] = np.sin(i * pi * dr[f"X{k}"] / L)
                z[f"kap{k}_{i}"] = np.cos(i * pi * dr[f"X{k}"] / L)
        z.update(zip(vel, np.asarray(qdv, float)))
        z.update(dr)
        zv = np.array([z.get(nm, 0.0) for nm in K.names])[used]
        mono = np.prod(zv[None, :] ** expo, axis=1)
        o = coef @ mono
        i0 = n * n
        return {"M": o[:i0].reshape(n, n), "f": o[i0:i0 + n], "Phi": o[i0 + n],
                "Phiq": o[i0 + n + 1:i0 + 2 * n + 1], "Phid": o[i0 + 2 * n + 1],
                "gamma": o[i0 + 2 * n + 2], "E": o[i0 + 2 * n + 3], "T": o[i0 + 2 * n + 4],
                "R": o[i0 + 2 * n + 5]}

    return evaluate


def solve_dae(ref):
    """q'' and lambda of the index-1 system [M Phi_q^T; Phi_q 0][qdd; lam] = [f; -gamma]."""
    n = len(ref["f"])
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = ref["M"]
    A[:n, n] = A[n, :n] = ref["Phiq"]
    sol = np.linalg.solve(A, np.concatenate([ref["f"], [-ref["gamma"]]]))
    return sol[:n], sol[n]


# --------------------------------------------------------------------------------------
# random test states

def make_params(N, M):
    """Unequal ropes, trolleys and bending stiffnesses, damping on: every term counts."""
    return Parameters(
        L=10.5, mu=0.4, EI_w=4.5e3, EI_v=6.1e3, n_girder=N, zeta_girder=0.04,
        m1=0.21, m2=0.34, X1_0=4.0, X2_0=6.5, l1=3.0, l2=3.7, mu_r=0.02,
        EA1=2.8e3, EA2=1.7e3, n_rope=M, zeta_rope=0.06, mp=1.05, d=2.5, J=0.9,
        g=9.81, theta_x1=0.0, theta_y1=0.0, theta_x2=0.0, theta_y2=0.0, equilibrium=False)


def ref_for(params):
    key = tuple(float(getattr(params, k)) for k in PARAM_NAMES)
    return reference(params.n_girder, params.n_rope, key)


def random_state(params, rng, consistent):
    """A random state: angles 0.1-0.4 rad of either sign, girder modes up to 3 cm, rope
    modes up to 2 mm, all velocities, drive positions, velocities and accelerations.
    With consistent=True, theta_x2 and its rate are then solved for Phi = 0, Phi' = 0
    (a state on the constraint manifold)."""
    N, M = params.n_girder, params.n_rope
    n = params.n_coordinates
    ref_fun = ref_for(params)
    while True:
        q = np.empty(n)
        q[:2 * N] = rng.uniform(-0.03, 0.03, 2 * N)
        q[2 * N:2 * N + 2 * M] = rng.uniform(-2e-3, 2e-3, 2 * M)
        q[-4:] = rng.choice([-1.0, 1.0], 4) * rng.uniform(0.1, 0.4, 4)
        qd = np.empty(n)
        qd[:2 * N] = rng.uniform(-0.3, 0.3, 2 * N)
        qd[2 * N:2 * N + 2 * M] = rng.uniform(-0.05, 0.05, 2 * M)
        qd[-4:] = rng.uniform(-0.5, 0.5, 4)
        X1 = rng.uniform(1.5, 4.5)
        X2 = X1 + params.d + rng.uniform(-0.5, 0.5)
        drives = [rng.uniform(-2, 2), rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.6),
                  X1, rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.6),
                  X2, rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.6)]
        if not consistent:
            return q, qd, drives
        q[-2] = q[-4]
        for _ in range(30):                       # Newton on theta_x2 for Phi = 0
            r = ref_fun(q, qd, drives)
            step = r["Phi"] / r["Phiq"][-2]
            q[-2] -= np.clip(step, -0.2, 0.2)
            if abs(step) < 1e-14:
                break
        r = ref_fun(q, qd, drives)
        if abs(r["Phi"]) > 1e-12 or not 0.05 < abs(q[-2]) < 0.6:
            continue                              # no root near: draw again
        qd[-2] -= r["Phid"] / r["Phiq"][-2]       # Phi' is linear in the velocities
        r = ref_fun(q, qd, drives)
        assert abs(r["Phid"]) < 1e-12
        return q, qd, drives


def kernel_args(drives):
    Y, Yd, Ydd, X1, X1d, X1dd, X2, X2d, X2dd = drives
    return (Y, X1, X2), (Yd, X1d, X2d), (Ydd, X1dd, X2dd)


def rel_matrix(K, R):
    """Max over entries of |K - R| / sqrt(|R_ii R_jj|) (R positive definite)."""
    dg = np.sqrt(np.abs(np.diag(R)))
    return float(np.max(np.abs(K - R) / np.outer(dg, dg)))


def rel_vector(K, R):
    """Max over entries of |K - R| / max(|R_i|, 1e-3 max|R|)."""
    scale = np.maximum(np.abs(R), 1e-3 * np.max(np.abs(R)))
    return float(np.max(np.abs(K - R) / scale))


CASES = [(0, 0), (1, 0), (0, 1), (0, 2), (1, 1), (2, 1), (2, 2), (3, 1), (4, 2), (7, 3)]
IDS = [f"N{n}M{m}" for n, m in CASES]
N_STATES = 8
REPORT = {}


@pytest.fixture(scope="module")
def report():
    yield REPORT
    lines = ["max relative differences, kernel vs. independent derivation:"]
    for key in sorted(REPORT):
        lines.append(f"  (N, M) = {key[0]}  {key[1]:<8s} {REPORT[key]:.3e}")
    print("\n" + "\n".join(lines))


def _record(report, NM, what, value):
    key = (str(NM), what)
    report[key] = max(report.get(key, 0.0), value)


@pytest.mark.parametrize("NM", CASES, ids=IDS)
def test_mass_matrix_force_constraint(NM, report):
    """Mass matrix, generalized force (everything but M q''), Phi and Phi_q at random
    states with all velocities and drive rates nonzero."""
    params = make_params(*NM)
    ref_fun = ref_for(params)
    eq = Equations(params)
    rng = np.random.default_rng(1000 + 10 * NM[0] + NM[1])
    for k in range(N_STATES):
        q, qd, drives = random_state(params, rng, consistent=False)
        Mk, fk, Phiqk, Phik = eq.static(q, *kernel_args(drives), qd=qd)
        r = ref_fun(q, qd, drives)
        errs = {"M": rel_matrix(Mk, r["M"]), "f": rel_vector(fk, r["f"]),
                "Phiq": rel_vector(Phiqk, r["Phiq"]),
                "Phi": abs(Phik - r["Phi"]) / params.d ** 2}
        for what, e in errs.items():
            _record(report, NM, what, e)
        with np.printoptions(precision=17, linewidth=200):
            assert errs["M"] < RTOL, f"mass matrix, state {k}: {errs['M']:.3e}\n{Mk - r['M']}"
            assert errs["f"] < RTOL, f"force, state {k}: {errs['f']:.3e}\nkernel {fk}\nref    {r['f']}"
            assert errs["Phiq"] < RTOL, f"Phi_q, state {k}\nkernel {Phiqk}\nref    {r['Phiq']}"
            assert errs["Phi"] < RTOL, f"Phi, state {k}: kernel {Phik!r}, ref {r['Phi']!r}"


@pytest.mark.parametrize("NM", CASES, ids=IDS)
def test_force_at_rest(NM, report):
    """Gravity and elastic forces alone: all velocities and drive rates zero."""
    params = make_params(*NM)
    ref_fun = ref_for(params)
    eq = Equations(params)
    rng = np.random.default_rng(2000 + 10 * NM[0] + NM[1])
    for k in range(N_STATES):
        q, qd, drives = random_state(params, rng, consistent=False)
        qd = np.zeros_like(qd)
        drives = [drives[0], 0.0, 0.0, drives[3], 0.0, 0.0, drives[6], 0.0, 0.0]
        _, fk, _, _ = eq.static(q, *kernel_args(drives), qd=qd)
        r = ref_fun(q, qd, drives)
        e = rel_vector(fk, r["f"])
        _record(report, NM, "f_rest", e)
        with np.printoptions(precision=17, linewidth=200):
            assert e < RTOL, f"force at rest, state {k}: {e:.3e}\nkernel {fk}\nref    {r['f']}"


@pytest.mark.parametrize("NM", CASES, ids=IDS)
def test_accelerations_and_multiplier(NM, report):
    """q'' and lambda of the index-1 DAE on the constraint manifold (Phi = 0, Phi' = 0),
    so that a constraint stabilisation (Baumgarte terms, projection) does not enter."""
    params = make_params(*NM)
    ref_fun = ref_for(params)
    eq = Equations(params)
    rng = np.random.default_rng(3000 + 10 * NM[0] + NM[1])
    for k in range(N_STATES):
        q, qd, drives = random_state(params, rng, consistent=True)
        qdd_k, lam_k = eq.accelerations(q, qd, *kernel_args(drives))
        qdd_r, lam_r = solve_dae(ref_fun(q, qd, drives))
        e_q = rel_vector(qdd_k, qdd_r)
        e_l = abs(lam_k - lam_r) / abs(lam_r)
        _record(report, NM, "qdd", e_q)
        _record(report, NM, "lambda", e_l)
        with np.printoptions(precision=17, linewidth=200):
            assert e_q < RTOL, f"qdd, state {k}: {e_q:.3e}\nkernel {qdd_k}\nref    {qdd_r}"
        assert e_l < RTOL, f"lambda, state {k}: kernel {lam_k!r}, ref {lam_r!r}"


@pytest.mark.parametrize("NM", CASES, ids=IDS)
def test_energy_output(NM, report):
    """The energy output against T + U of the reference at random states."""
    params = make_params(*NM)
    ref_fun = ref_for(params)
    eq = Equations(params)
    rng = np.random.default_rng(4000 + 10 * NM[0] + NM[1])
    for k in range(N_STATES):
        q, qd, drives = random_state(params, rng, consistent=True)
        E_k = eq.outputs(q, qd, [drives[i] for i in (0, 1, 3, 4, 6, 7)])["energy"]
        r = ref_fun(q, qd, drives)
        e = abs(E_k - r["E"]) / max(abs(r["E"]), r["T"])
        _record(report, NM, "energy", e)
        assert e < RTOL, f"energy, state {k}: kernel {E_k!r}, ref {r['E']!r} (T = {r['T']!r})"


@pytest.mark.parametrize("NM", [(1, 1), (2, 2)], ids=["N1M1", "N2M2"])
def test_reference_power_balance(NM):
    """Self-check of the reference: with the drives at rest, dE/dt = -2 R along its own
    motion (R the Rayleigh function), E differenced centrally along (qd, qdd)."""
    params = make_params(*NM)
    ref_fun = ref_for(params)
    rng = np.random.default_rng(5000 + 10 * NM[0] + NM[1])
    for _ in range(3):
        q, qd, drives = random_state(params, rng, consistent=True)
        drives = [drives[0], 0.0, 0.0, drives[3], 0.0, 0.0, drives[6], 0.0, 0.0]
        r = ref_fun(q, qd, drives)
        qd[-2] -= r["Phid"] / r["Phiq"][-2]
        r = ref_fun(q, qd, drives)
        qdd, _ = solve_dae(r)
        h = 1e-5
        Ep = ref_fun(q + h * qd + 0.5 * h * h * qdd, qd + h * qdd, drives)["E"]
        Em = ref_fun(q - h * qd + 0.5 * h * h * qdd, qd - h * qdd, drives)["E"]
        dE = (Ep - Em) / (2 * h)
        assert abs(dE + 2 * r["R"]) < 1e-6 * max(1.0, r["T"]), (dE, -2 * r["R"])
