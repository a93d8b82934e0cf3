"""The controller's C design (fmu_src/control/) against the Python design it replaced
(tests/control_reference.py, numpy and scipy) and against scipy itself.

The C library's modal basis is canonical (control.h, design.c): the undamped modes from a
Jacobi eigen-decomposition, a cluster of equal frequencies in the basis its forcing defines,
signs by a fixed rule. The old design's basis was whatever numpy's eigensolver returned, and
its gains depend on the basis (the Riccati regularization 1e-6 trace I is not invariant), so
the comparisons are of two kinds: basis-invariant quantities of the models (Markov
parameters C A^j b, frequencies), and the old design code run on the C library's own design
model (the same basis: gains, filter and closed-loop commands then agree to round-off).
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from support import control_reference as ref
from crane import CraneModel, Parameters, control, linearize

STEP = 0.01
LIMITS = {"limit.aGirder": 0.1, "limit.vGirder": 0.5, "limit.aTrolley": 0.1, "limit.vTrolley": 0.5}
DESIGNS = {"rigid": Parameters(n_girder=0, n_rope=0),
           "rigid traverse": Parameters(n_girder=0, n_rope=0, X1_0=1.0, X2_0=3.5),
           "baseline": Parameters(), "baseline traverse": Parameters(X1_0=1.0, X2_0=3.5),
           "soft girder": Parameters(EI_w=1.5e3, EI_v=1.5e3)}
RIGID = ("rigid", "rigid traverse")


def rel(a, b):
    return np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b))


def markov(m, j):
    return m.C @ np.linalg.matrix_power(m.A, j) @ m.b


def as_reference(m: control.AxisModel) -> ref.AxisModel:
    return ref.AxisModel(m.A, m.b, m.C, m.y0, m.swing_omega, m.swing_zeta)


@pytest.mark.parametrize("design", DESIGNS)
def test_linearization_equals_crane_linearize(design):
    """The C linearization (Householder tangent space) and crane.linearize (SVD null space)
    are the same model in two bases: equal Markov parameters C A^j B (j < 6), mechanical
    eigenvalues, D and y0; the same tangent space (T T^T)."""
    params = DESIGNS[design]
    c, py = control.linearization(params), linearize(params)
    assert c["k"] == py.n_independent
    for j in range(6):
        expected = py.C @ np.linalg.matrix_power(py.A, j) @ py.B
        assert rel(c["C"] @ np.linalg.matrix_power(c["A"], j) @ c["B"], expected) < 1e-9, j
    k = c["k"]
    lam_c, lam_p = (np.linalg.eigvals(a[:2 * k, :2 * k]) for a in (c["A"], py.A))
    lam_c, lam_p = lam_c[np.argsort(lam_c.imag)], lam_p[np.argsort(lam_p.imag)]
    assert np.max(np.abs(lam_c - lam_p)) < 1e-9 * np.max(np.abs(lam_p))
    assert np.allclose(c["D"], py.D, rtol=0, atol=1e-9 * np.max(np.abs(py.D)))
    assert np.allclose(c["y0"], py.y0, rtol=0, atol=1e-12)
    assert np.allclose(c["T"] @ c["T"].T, py.T @ py.T.T, rtol=0, atol=1e-12)
    assert np.allclose(c["T"].T @ c["T"], np.eye(k), rtol=0, atol=1e-14)


@pytest.mark.parametrize("reduce", [True, False])
@pytest.mark.parametrize("design", DESIGNS)
def test_axis_models_equal_the_python_design_models(design, reduce):
    """The same modes kept (the same number of states), the same swing frequency and the
    same input-output behaviour (Markov parameters C A^j b) as the old axis_model: for
    j < 2n on the design models; unreduced (every mode the input reaches, up to 85 rad/s)
    for j <= 6, beyond which the fast modes amplify the linearizations' own round-off (the
    two linearizations' C A^j B differ by 3e-7 at j = 9)."""
    params = DESIGNS[design]
    lin = linearize(params)
    for model, axis in zip(control.axis_models(params, reduce), ref.AXES):
        old = ref.axis_model(lin, axis, reduce)
        assert model.A.shape == old.A.shape, axis.name
        assert abs(model.swing_omega / old.swing_omega - 1) < 1e-12
        assert np.allclose(model.y0, old.y0, rtol=0, atol=1e-12)
        for j in range(2 * model.A.shape[0] if reduce else 7):
            assert rel(markov(model, j), markov(old, j)) < 1e-8, (axis.name, j)


def test_modal_basis_is_canonical():
    """Each kept mode is a 2 x 2 block [[0, w], [-w, 0]] (eta, eta'/w of a mass-normalized
    undamped mode), its input entering eta' alone, with a positive sign; the two axes' equal
    swing frequencies (the rigid crane's two sways, one cluster) split by their forcing."""
    for model in control.axis_models(DESIGNS["rigid"]):
        w = model.swing_omega
        assert np.allclose(model.A[:2, :2], [[0, w], [-w, 0]], rtol=0, atol=1e-12)
        assert abs(model.b[0]) < 1e-12 and model.b[1] > 0


@pytest.mark.parametrize("design", DESIGNS)
def test_gains_and_filter_equal_the_python_design_on_the_same_model(design):
    """The old lqr_design (scipy's expm and solve_discrete_are) on the C design model:
    K within 1e-9 relative (measured 2e-13 - 3e-11); the Kalman gain L within 1e-9 on the
    rigid designs (the FMU's default; measured 2e-12 - 4e-12) and within 2e-8 on the elastic
    ones (measured up to 1.1e-8 on the baseline traverse: there the filter's Riccati
    solution is 1e-4 and C P C' + R has condition 1e4, and the two solvers' round-off is
    amplified by that much); the discretization and the target state to 1e-15."""
    for model in control.axis_models(DESIGNS[design]):
        c = control.lqr_design(model, STEP, control.Tuning())
        old = ref.lqr_design(as_reference(model), STEP, ref.Tuning())
        assert rel(c.K, old.K) < 1e-9
        assert rel(c.L, old.L) < (1e-9 if design in RIGID else 2e-8)
        assert rel(c.Ad, old.Ad) < 1e-14 and rel(c.bd, old.bd) < 1e-14
        assert rel(c.target, old.target) < 1e-14


def _riccati_residual(a, b, q, r, x):
    rhs = a.T @ x @ a - a.T @ x @ b @ np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a) + q
    return np.max(np.abs(x - rhs)) / np.max(np.abs(x))


@pytest.mark.parametrize("design", DESIGNS)
def test_gains_against_scipy_solve_discrete_are(design):
    """The LQR of the delayed system (x, u) rebuilt here from the C design's Ad, bd and the
    tuning, solved by scipy: the C gain equals scipy's to 1e-9 relative; the C solution's
    Riccati residual (reported by the library, and recomputed here from its gain's
    closed loop being stable) below 1e-12."""
    t = control.Tuning()
    for model in control.axis_models(DESIGNS[design]):
        c = control.lqr_design(model, STEP, t)
        n = c.Ad.shape[0]
        W = np.diag([t.q_position, t.q_speed, t.q_angle, t.q_angle, t.q_rate, t.q_rate])
        Q = model.C.T @ W @ model.C
        Q += 1e-6 * np.trace(Q) / n * np.eye(n)
        As = np.block([[c.Ad, c.bd[:, None]], [np.zeros((1, n + 1))]])
        Bs = np.concatenate([np.zeros(n), [1.0]])[:, None]
        Qs, R = scipy.linalg.block_diag(Q, np.zeros((1, 1))), np.array([[t.r]])
        P = scipy.linalg.solve_discrete_are(As, Bs, Qs, R)
        K = np.linalg.solve(R + Bs.T @ P @ Bs, Bs.T @ P @ As)[0]
        assert rel(c.K, K) < 1e-9
        assert _riccati_residual(As, Bs, Qs, R, P) < 1e-9          # scipy's own, for scale
        assert c.residual_lqr < 1e-12 and c.residual_kalman < 1e-12
        closed = np.linalg.eigvals(As - Bs @ c.K[None, :])
        assert np.max(np.abs(closed)) < 1.0


def _reference_controller(mode, design):
    """The old Controller with the C library's design models (the same basis)."""
    c = ref.Controller.__new__(ref.Controller)
    c.axes = [ref.AxisController(axis, mode, as_reference(m), STEP, LIMITS[axis.limit_a],
                                 LIMITS[axis.limit_v], ref.Tuning())
              for axis, m in zip(ref.AXES, control.axis_models(design))]
    c._names = None
    return c


@pytest.mark.parametrize("mode", ["lqr", "zvd", "trapezoid"])
def test_closed_loop_commands_equal_the_python_law_over_a_45_s_move(mode):
    """Both moves at once (girder 6 m, trolleys 6 m) on the elastic baseline crane
    (CraneModel, the C core) for 45 s, the C controller closing the loop and the old Python
    law fed the same measurements: every command within 1e-9 m/s2 (measured 1e-13 - 1e-12)."""
    design = Parameters(n_girder=0, n_rope=0, X1_0=1.0, X2_0=3.5)
    values = {**LIMITS, "mode": {"lqr": 1, "zvd": 2, "trapezoid": 3}[mode],
              "design.girder.modes": 0, "design.rope.modes": 0, "design.trolley1.x0": 1.0,
              "design.trolley2.x0": 3.5}
    c, old = control.Controller(values), _reference_controller(mode, design)
    crane = CraneModel(Parameters(X1_0=1.0, X2_0=3.5))
    u, out, worst = (0.0, 0.0, 0.0), crane.output_dict(), 0.0
    targets = {"target.y": 6.0, "target.x": 7.0}
    for k in range(4500):
        a, b = c.step(out, targets), old.step(out, targets)
        worst = max(worst, max(abs(a[n] - b[n]) for n in a))
        crane.advance((k + 1) * STEP, u)
        u, out = (a["girder.a"], a["trolley1.a"], a["trolley2.a"]), crane.output_dict()
    print(f"{mode}: largest command difference {worst:.3g} m/s2")
    assert worst <= 1e-9
    assert abs(out["girder.y"] - 6.0) < 1e-5 and abs(out["trolley1.x"] - 7.0) < 1e-5


def test_plans_equal_the_python_planner():
    """The move planner (Brent's method on the zero-order-hold distance) and the shaper."""
    for distance in (6.0, -3.0, 1.0, 0.05, 1e-4):
        for final in (None, (0.03, 1.87)):
            new = control.move_steps(distance, 0.1, 0.5, STEP, *(final or ()))
            old = ref.move_steps(distance, 0.1, 0.5, STEP, *(final or ()))
            assert new.shape == old.shape and np.max(np.abs(new - old)) < 1e-12
    shaper = control.zvd_shaper(1.6787666475209964, 0.05, STEP)
    old = ref.zvd_shaper(1.6787666475209964, 0.05, STEP)
    assert np.allclose(shaper[0], old[0], rtol=1e-15) and np.array_equal(shaper[1], old[1])
    a = control.shaped_move(6.0, 0.1, 0.5, STEP, shaper, 0.01)
    b = ref.shaped_move(6.0, 0.1, 0.5, STEP, old, 0.01)
    assert a.shape == b.shape and np.max(np.abs(a - b)) < 1e-12


@pytest.mark.parametrize("values,name", [
    ({"limit.aGirder": -0.1}, "limit.aGirder"), ({"design.rope1.l": 0.0}, "design.rope1.l"),
    ({"mode": 7}, "mode"), ({"approach.band": -0.01}, "approach.band"),
    ({"sampleTime": 0.0}, "sampleTime"), ({"zvd.zeta": 1.0}, "zvd.zeta")])
def test_bad_parameters_are_named(values, name):
    with pytest.raises(control.DesignError, match=f"invalid controller parameter {name} = ") as e:
        control.Controller({**LIMITS, **values})
    assert e.value.name == name
