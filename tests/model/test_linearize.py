"""The linearization about the static equilibrium (crane.linearize), the modal analysis that
comes from it, and the swing-rate outputs.

The rigid crane's closed form (N = M = 0, inextensible ropes of equal length l, trolleys
prescribed and d apart, so the ropes hang vertically and the cargo bar has no axial force):
of the four angles one constraint leaves three motions. Both pendulums swinging together in
either plane translate the bar: per rope, cargo half-mass m_p/2 at l and the rope's own
mass mu_r l spread along it, so

    omega_sway^2 = (g / l) (m_p + mu_r l) / (m_p + 2/3 mu_r l)      (in-plane and out-of-plane)

Out of plane in antiphase (theta_y1 = -theta_y2) the bar yaws about its centre, which stays
put: the lugs move +-l theta, the bar turns 2 l theta / d, both lugs rise l theta^2 / 2, so

    omega_yaw^2 = (g / l) (m_p + mu_r l) / (4 J / d^2 + 2/3 mu_r l).

(In-plane antiphase would change the lug distance to first order: the constraint removes it.)
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from crane import CraneModel, Parameters, ParameterError, linearize
from crane.model import Equations
from crane.modes import natural_frequencies

RIGID = dict(n_girder=0, n_rope=0)
CASES = {
    "rigid": Parameters(**RIGID),
    "baseline": Parameters(),
    # off-centre trolleys (unequal sag, tilted cargo), damping, unequal ropes, more modes
    "traverse-damped": Parameters(X1_0=1.0, X2_0=3.5, zeta_girder=0.05, zeta_rope=0.1, l2=3.0,
                                  n_girder=2, n_rope=2, EI_w=1.5e3, EI_v=1.5e3, EA1=2.8e2),
}


def _blocks(lin):
    k = lin.n_independent
    return k, slice(k, 2 * k)


def _fd_accelerations(lin, h=1e-6):
    """Rows z'' of A and B by central differences of the nonlinear model's accelerations
    (Equations.accelerations: the index-1 DAE solve with the constraint force), each
    perturbation of the state mapped to q, q', p, p' by q = q0 + T z + G dp."""
    p = lin.params
    eq = Equations(p)
    k = lin.n_independent
    pos = np.array([p.Y0, p.X1_0, p.X2_0])
    nx = 2 * k + 6

    def zdd(x, u):
        z, zd, dp, dv = np.split(x, [k, 2 * k, 2 * k + 3])
        q = lin.q0 + lin.T @ z + lin.G @ dp
        qd = lin.T @ zd + lin.G @ dv
        qdd, _ = eq.accelerations(q, qd, pos + dp, dv, u)
        return lin.T.T @ qdd

    A = np.column_stack([(zdd(h * e, np.zeros(3)) - zdd(-h * e, np.zeros(3))) / (2 * h)
                         for e in np.eye(nx)])
    B = np.column_stack([(zdd(np.zeros(nx), h * e) - zdd(np.zeros(nx), -h * e)) / (2 * h)
                         for e in np.eye(3)])
    return A, B, zdd(np.zeros(nx), np.zeros(3))


@pytest.mark.parametrize("case", CASES)
def test_state_matrices_equal_finite_differences_of_the_nonlinear_model(case):
    lin = linearize(CASES[case])
    k, rows = _blocks(lin)
    A_fd, B_fd, at_rest = _fd_accelerations(lin)
    assert np.max(np.abs(at_rest)) < 1e-10          # q0 is an equilibrium
    scale_A = np.max(np.abs(lin.A[rows]))
    assert np.max(np.abs(lin.A[rows] - A_fd)) <= 1e-6 * scale_A
    assert np.max(np.abs(lin.B[rows] - B_fd)) <= 1e-6 * np.max(np.abs(lin.B[rows]))
    # kinematic rows: z' and the drives are integrators
    assert np.array_equal(lin.A[:k, k:2 * k], np.eye(k))
    assert np.array_equal(lin.B[2 * k + 3:], np.eye(3))


def test_rigid_swing_frequencies_equal_the_closed_form():
    p = CASES["rigid"]
    lin = linearize(p)
    g, l, mp, mr = p.g, p.l1, p.mp, p.mu_r
    sway = np.sqrt(g / l * (mp + mr * l) / (mp + 2 / 3 * mr * l))
    yaw = np.sqrt(g / l * (mp + mr * l) / (4 * p.J / p.d ** 2 + 2 / 3 * mr * l))
    expected = np.array([sway, sway, yaw])
    assert lin.omega.shape == (3,)
    assert np.max(np.abs(lin.omega / expected - 1)) < 1e-9
    assert np.max(np.abs(lin.zeta)) < 1e-9
    # and the trolley masses play no part (the trolleys are prescribed)
    heavy = linearize(p.replace(m1=5.0, m2=7.0))
    assert np.max(np.abs(heavy.omega / expected - 1)) < 1e-9


@pytest.mark.parametrize("case", CASES)
def test_modal_analysis_agrees_with_the_eigenvalues(case):
    p = CASES[case]
    lin = linearize(p)
    omega, shapes = natural_frequencies(p)
    assert shapes.shape == (p.n_coordinates, p.n_coordinates - 1)
    undamped = linearize(p.replace(zeta_girder=0.0, zeta_rope=0.0))
    assert np.max(np.abs(undamped.omega / omega - 1)) < 1e-9
    assert np.max(np.abs(undamped.zeta)) < 1e-9
    if p.zeta_girder or p.zeta_rope:  # damped: eigenvalues with negative real parts, near omega
        assert np.all(lin.eigenvalues.real < 0)
        assert np.all(lin.zeta > 0)
        # the swing and the girder's modes stay lightly damped near their undamped frequency
        # (Kelvin-Voigt damping overdamps the higher rope modes: real eigenvalues, zeta = 1)
        assert np.all(lin.zeta[:5] < 0.2)
        assert np.max(np.abs(lin.omega[:5] / omega[:5] - 1)) < 0.02
    # mode shapes: on the tangent space, M-orthogonal
    eq = Equations(p)
    Mm, _, Phiq, _ = eq.static(lin.q0, (p.Y0, p.X1_0, p.X2_0))
    assert np.max(np.abs(Phiq @ shapes)) < 1e-12 * np.max(np.abs(Phiq))
    modal_mass = shapes.T @ Mm @ shapes
    off = modal_mass - np.diag(np.diag(modal_mass))
    assert np.max(np.abs(off)) < 1e-9 * np.max(np.diag(modal_mass))


def _linear_and_nonlinear(lin, names, amplitude, dt=0.01, steps=600):
    """Outputs (minus their equilibrium values) of the linear model, integrated exactly over
    each zero-order-hold step (matrix exponential), and of CraneModel under the same small
    move: girder and trolleys accelerate for 2 s and brake for 2 s."""
    nx = lin.A.shape[0]
    Phi = scipy.linalg.expm(np.block([[lin.A, lin.B], [np.zeros((3, nx + 3))]]) * dt)
    Ad, Bd = Phi[:nx, :nx], Phi[:nx, nx:]
    # the model's initial state holds theta_x1 (README, Initial state): with off-centre
    # trolleys it swings by ~4e-5 rad when released; the run without input takes that out
    driven, free = CraneModel(lin.params), CraneModel(lin.params)
    rows = [lin.output_names.index(n) for n in names]
    x = np.zeros(nx)
    lin_y, non_y = [], []
    for i in range(steps):
        t = i * dt
        u = amplitude * np.array([2.0, 1.0, 1.0]) * (1.0 if t < 2.0 else -1.0 if t < 4.0 else 0.0)
        x = Ad @ x + Bd @ u
        driven.advance((i + 1) * dt, u)
        free.advance((i + 1) * dt)
        lin_y.append((lin.C @ x + lin.D @ u)[rows])
        non_y.append((driven.outputs() - free.outputs())[rows])
    return np.array(lin_y), np.array(non_y)


def test_linear_response_matches_the_nonlinear_model_for_a_small_move():
    """A, B, C, D together against CraneModel: the difference is the nonlinearity, so it is
    small (a few per cent at these ~1e-3 rad, 4 cm moves, mostly the trolleys' motion along
    the curved mode shapes) and halves, at least, with the amplitude. A wrong matrix gives an error that
    does not shrink."""
    lin = linearize(Parameters(X1_0=1.0, X2_0=3.5))
    names = ["rope1.thetaX", "rope2.thetaY", "rope1.thetaXRate", "rope2.thetaYRate",
             "trolley1.x", "girder.wMid", "girder.v1", "cargo.y"]
    errors = []
    for amplitude in (0.01, 0.005):
        lin_y, non_y = _linear_and_nonlinear(lin, names, amplitude)
        peak = np.max(np.abs(non_y), axis=0)
        assert np.all(peak > 0)
        errors.append(np.max(np.abs(lin_y - non_y), axis=0) / peak)
    big, small = errors
    report = str(dict(zip(names, big.round(5))))
    assert np.all(big < 0.05), report
    moving = big > 1e-9        # trolley1.x is exact (a prescribed drive)
    assert np.all(big[moving] / small[moving] > 1.7), str(big / small)


def test_bad_parameters_are_named():
    with pytest.raises(ParameterError, match="rope1.l"):
        linearize(Parameters(l1=0.0))


def test_swing_rates_are_the_time_derivatives_of_the_angles():
    """The rate outputs against central differences of the angles of a 1-ms run of a swinging,
    elastic crane driven in both directions."""
    p = Parameters(theta_x1=0.05, theta_y1=0.04, theta_y2=0.03, equilibrium=False)
    model = CraneModel(p)
    dt = 1e-3
    names = ["rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY"]
    rates = [n + "Rate" for n in names]
    angle, rate = [], []
    for i in range(2000):
        model.advance((i + 1) * dt, (0.05, 0.03, 0.03))
        out = model.output_dict()
        angle.append([out[n] for n in names])
        rate.append([out[n] for n in rates])
    angle, rate = np.array(angle), np.array(rate)
    central = (angle[2:] - angle[:-2]) / (2 * dt)
    assert np.max(np.abs(rate)) > 0.02
    # central differences err by dt^2/6 |theta'''| <~ 1e-7 rad/s here
    assert np.max(np.abs(central - rate[1:-1])) < 1e-6
