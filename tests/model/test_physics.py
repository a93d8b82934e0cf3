"""The model core against invariants and closed-form limits (README, "The model" and "Verification")."""
import math

import numpy as np
import pytest
import scipy.optimize

from crane import CraneModel, Equations, Parameters, simulate
from crane.modes import natural_frequencies
from crane.profiles import Trapezoid, step_accelerations
from support.cranes import two_load_deflection

BASE = Parameters()
STIFF = BASE.replace(EI_w=4.5e5, EI_v=4.5e5, EA1=2.8e5, EA2=2.8e5)   # the validation's crane
ANGLES = ("rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY")


def zero_crossing_period(t, x):
    """Mean period from the upward zero crossings of x(t) - mean, linearly interpolated."""
    x = x - x.mean()
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return (tc[-1] - tc[0]) / (len(tc) - 1)


@pytest.mark.parametrize("params", [BASE, STIFF], ids=["baseline", "stiff"])
def test_energy_is_conserved_from_undeformed_start(params):
    p = params.replace(equilibrium=False, theta_x1=0.05, theta_x2=0.05, theta_y1=0.03,
                       theta_y2=0.03)
    r = simulate(p, 60.0, 0.02)
    E = r["energy"]
    assert np.ptp(E) / abs(E[0]) < 1e-6
    assert np.max(np.abs(r["constraintResidual"])) < 1e-9
    # the undeformed start really excites the girder: it drops through its static sag
    sag = CraneModel(params).output_dict()["girder.wMid"]
    assert np.ptp(r["girder.wMid"]) > 1.5 * sag


def test_damping_only_dissipates():
    p = BASE.replace(equilibrium=False, theta_x1=0.05, theta_x2=0.05, zeta_girder=0.1,
                     zeta_rope=0.1)
    r = simulate(p, 30.0, 0.01)
    E = r["energy"]
    assert np.all(np.diff(E) <= 1e-9 * abs(E[0]))     # never gains energy, drives at rest
    assert E[0] - E[-1] > 0.1                          # and loses the vibration's (J)
    # the girder settles into its static sag: the equilibrium start's value
    sag = CraneModel(p.replace(equilibrium=True)).output_dict()["girder.wMid"]
    assert r["girder.wMid"][-200:].mean() == pytest.approx(sag, rel=1e-3)


def test_constraint_holds_over_600_s():
    p = BASE.replace(theta_x1=0.05, theta_x2=0.05, theta_y1=0.03, theta_y2=0.03)
    r = simulate(p, 600.0, 0.5)
    assert np.max(np.abs(r["constraintResidual"])) < 1e-9


def test_static_equilibrium_against_beam_formula():
    p = BASE.replace(n_girder=7, n_rope=3)
    out = CraneModel(p).output_dict()
    cargo_half = p.mp * p.g / 2
    loads = [(p.X1_0, p.m1 * p.g + p.mu_r * p.g * p.l1 + cargo_half),
             (p.X2_0, p.m2 * p.g + p.mu_r * p.g * p.l2 + cargo_half)]
    for name, x in (("girder.w1", p.X1_0), ("girder.w2", p.X2_0), ("girder.wMid", p.L / 2)):
        exact = two_load_deflection(x, loads, p.L, p.EI_w)
        assert out[name] == pytest.approx(exact, rel=1e-3), name
    for name in ("girder.v1", "girder.v2", "girder.vMid", "rope1.stretch", "rope2.stretch"):
        assert abs(out[name]) < 1e-12
    for k in (1, 2):
        assert out[f"rope{k}.tension"] == pytest.approx(cargo_half + p.mu_r * p.g * p.l1, rel=1e-12)
    assert abs(out["constraintResidual"]) < 1e-14
    assert abs(out["cargo.axialForce"]) < 1e-9


def test_asymmetric_equilibrium_satisfies_constraint():
    # trolleys off-centre: unequal sag, so thetaX2 must tilt for the lugs to stay d apart
    p = BASE.replace(X1_0=1.0, X2_0=3.5, n_girder=5, n_rope=2)
    m = CraneModel(p)
    out = m.output_dict()
    assert abs(out["constraintResidual"]) < 1e-14
    assert out["girder.w1"] != pytest.approx(out["girder.w2"], rel=1e-2)
    assert out["rope2.thetaX"] != 0
    # released, only the held swing angle (thetaX1 = 0 instead of its own equilibrium)
    # moves a little; the girder and ropes were already in equilibrium
    m.advance(2.0)
    after = m.output_dict()
    assert abs(after["rope1.thetaX"]) < 1e-3
    for name in ("girder.w1", "girder.w2"):
        assert after[name] == pytest.approx(out[name], rel=1e-3)


def bounce_closed_form(p):
    """Fixed rod with an end mass m_p/2: beta l tan(beta l) = mu_r l / (m_p / 2)."""
    ratio = p.mu_r * p.l1 / (p.mp / 2)
    bl = scipy.optimize.brentq(lambda x: x * math.tan(x) - ratio, 1e-9, math.pi / 2 - 1e-9)
    return bl / p.l1 * math.sqrt(p.EA1 / p.mu_r)


def bounce_frequency(p):
    """The mode with the largest vertical cargo motion per unit modal mass: both ropes'
    uniform stretch c_k1 in phase."""
    omega, shapes = natural_frequencies(p)
    model = CraneModel(p)
    Mm = model.equations.static(model.q, (p.Y0, p.X1_0, p.X2_0))[0]
    c11, c21 = 2 * p.n_girder, 2 * p.n_girder + p.n_rope
    heave = [abs(v[c11] + v[c21]) / math.sqrt(v @ Mm @ v) for v in shapes.T]
    return omega[int(np.argmax(heave))]


@pytest.mark.parametrize("M, mu_r, tol", [(3, 0.005, 5e-3), (1, 0.005, 1e-2), (3, 0.05, 5e-3)])
def test_rope_bounce_frequency_against_rod_with_end_mass(M, mu_r, tol):
    p = BASE.replace(EI_w=4.5e9, EI_v=4.5e9, n_rope=M, mu_r=mu_r)
    assert bounce_frequency(p) == pytest.approx(bounce_closed_form(p), rel=tol)


@pytest.mark.parametrize("length", [3.5, 10.5])
@pytest.mark.parametrize("plane", ["thetaX", "thetaY"])
def test_pendulum_limit(length, plane):
    key = "theta_x" if plane == "thetaX" else "theta_y"
    p = BASE.replace(EI_w=4.5e6, EI_v=4.5e6, EA1=2.8e6, EA2=2.8e6, mu_r=1e-5, l1=length,
                     l2=length, **{key + "1": 0.01, key + "2": 0.01})
    T = 2 * math.pi * math.sqrt(length / p.g)
    r = simulate(p, 6.2 * T, 0.01)
    for k in (1, 2):
        assert zero_crossing_period(r["time"], r[f"rope{k}.{plane}"]) == pytest.approx(T, rel=2e-3)


def test_rigid_crane_follows_closed_form_under_constant_trolley_acceleration():
    a = 0.02
    p = BASE.replace(n_girder=0, n_rope=0, mu_r=1e-6, X1_0=1.0, X2_0=3.5)
    r = simulate(p, 10.0, 0.01, lambda t: (0.0, a, a))
    omega = math.sqrt(p.g / p.l1)
    expected = -(a / p.g) * (1 - np.cos(omega * r["time"]))
    for k in (1, 2):
        assert np.max(np.abs(r[f"rope{k}.thetaX"] - expected)) < 0.01 * 2 * a / p.g
    assert r["trolley1.x"][-1] == pytest.approx(1.0 + a * 50, rel=1e-12)


def test_static_deflection_converges_monotonically_in_modes():
    # Ritz from nested sine subspaces: the work of the loads grows monotonically, and the
    # mid-span deflection's error against the beam formula shrinks monotonically (the
    # deflection itself need not: the mode terms alternate in sign at mid-span)
    p = BASE
    loads = [(p.X1_0, (p.m1 + p.mu_r * p.l1 + p.mp / 2) * p.g),
             (p.X2_0, (p.m2 + p.mu_r * p.l2 + p.mp / 2) * p.g)]
    exact = two_load_deflection(p.L / 2, loads, p.L, p.EI_w)
    work, error = [], []
    for N in (1, 3, 5, 7):
        out = CraneModel(p.replace(n_girder=N)).output_dict()
        work.append(loads[0][1] * out["girder.w1"] + loads[1][1] * out["girder.w2"])
        error.append(abs(out["girder.wMid"] - exact))
    assert np.all(np.diff(work) > 0)
    assert np.all(np.diff(error) < 0)
    assert error[-1] < 1e-3 * exact


@pytest.mark.parametrize("changes", [dict(n_girder=5), dict(n_rope=3)])
def test_swing_period_converged_in_modes(changes):
    base = natural_frequencies(BASE)[0][:2]
    finer = natural_frequencies(BASE.replace(**changes))[0][:2]
    assert np.all(np.abs(finer / base - 1) < 1e-3)
    assert base[0] == pytest.approx(math.sqrt(BASE.g / BASE.l1), rel=0.02)


def test_symmetric_girder_travel_stays_symmetric():
    p = BASE.replace(equilibrium=False, theta_x1=0.05, theta_x2=0.05)
    r = simulate(p, 60.0, 0.01, step_accelerations(0.01, girder=Trapezoid(0.133, 0, 15, 45, 60)))
    assert np.max(np.abs(r["rope1.thetaY"])) > 1e-3
    assert np.max(np.abs(r["rope1.thetaY"] - r["rope2.thetaY"])) < 1e-9
    assert np.max(np.abs(r["girder.w1"] - r["girder.w2"])) < 1e-9


def test_inextensible_rope_tension_from_force_balance():
    # M = 0 has no stretch coordinate: its tension comes from the lug's force balance; it
    # must match a very stiff elastic rope's constitutive tension, statically and in motion
    rigid = BASE.replace(n_rope=0, X1_0=1.0, X2_0=3.5, theta_y1=0.05, theta_y2=0.05)
    stiff = rigid.replace(n_rope=1, EA1=2.8e6, EA2=2.8e6)
    out = CraneModel(rigid.replace(theta_y1=0.0, theta_y2=0.0, X1_0=4.0, X2_0=6.5)).output_dict()
    assert out["rope1.tension"] == pytest.approx(rigid.mp * rigid.g / 2 + rigid.mu_r * rigid.g * rigid.l1, rel=1e-12)
    drive = lambda t: (0.0, 0.02, 0.02)
    a, b = simulate(rigid, 20.0, 0.01, drive), simulate(stiff, 20.0, 0.01, drive)
    for k in (1, 2):
        assert np.ptp(a[f"rope{k}.tension"]) > 5e-3           # it does vary with the swing
        assert np.max(np.abs(a[f"rope{k}.tension"] - b[f"rope{k}.tension"])) < 1e-4 * a[f"rope{k}.tension"][0]
