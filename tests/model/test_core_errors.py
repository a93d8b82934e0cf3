"""Bad parameters and inputs give a clear error naming the culprit; failures change nothing."""
import math

import numpy as np
import pytest

from crane import CraneModel, InputError, ParameterError, Parameters, SolverError

BASE = Parameters()


@pytest.mark.parametrize("changes, name", [
    (dict(L=0.0), "girder.L"), (dict(L=-1.0), "girder.L"), (dict(mu=0.0), "girder.mu"),
    (dict(EI_w=-4.5e3), "girder.EIw"), (dict(EI_v=0.0), "girder.EIv"),
    (dict(m1=0.0), "trolley1.m"), (dict(mp=-1.0), "cargo.m"), (dict(l2=0.0), "rope2.l"),
    (dict(EA1=0.0), "rope1.EA"), (dict(mu_r=0.0), "rope.mu"), (dict(g=0.0), "g"),
    (dict(X1_0=-0.1), "trolley1.x0"), (dict(X2_0=10.6), "trolley2.x0"),
    (dict(n_girder=11), "girder.modes"), (dict(n_rope=-1), "rope.modes"),
    (dict(n_girder=2.5), "girder.modes"), (dict(d=9.6), "cargo.d"), (dict(d=0.0), "cargo.d"),
    (dict(zeta_girder=-0.1), "girder.zeta"), (dict(zeta_rope=1.0), "rope.zeta"),
    (dict(EA2=math.nan), "rope2.EA"), (dict(J=math.inf), "cargo.J"),
    (dict(theta_x1=2.0), "init.thetaX1"),
])
def test_invalid_parameter_names_itself(changes, name):
    with pytest.raises(ParameterError) as info:
        CraneModel(BASE.replace(**changes))
    assert info.value.name == name
    value = next(iter(changes.values()))
    assert name in str(info.value) and repr(value) in str(info.value)
    assert "must be" in str(info.value)


def test_lug_spacing_the_cargo_cannot_hang_from():
    # reachable in principle, but not at the given angles: |p2 - p1| = d has no thetaX2
    with pytest.raises(ParameterError, match="cargo.d"):
        CraneModel(BASE.replace(d=2.5 + 6.9, theta_x1=-0.3))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_rejected_and_state_kept(bad):
    m = CraneModel(BASE.replace(theta_x1=0.05, theta_x2=0.05))
    m.advance(1.0)
    before = m.get_state()
    with pytest.raises(InputError, match="trolley2.a"):
        m.advance(1.1, (0.0, 0.0, bad))
    assert m.get_state() == before
    m.advance(1.1)
    assert np.all(np.isfinite(m.outputs()))


def test_trolley_driven_off_the_girder():
    m = CraneModel(BASE)
    with pytest.raises(InputError, match="trolley1"):
        m.advance(10.0, (0.0, 1.0, 0.0))
    assert m.t == 0.0


def test_divergence_raises_and_keeps_state():
    m = CraneModel(BASE.replace(X1_0=1.0, X2_0=3.5))
    before = m.get_state()
    with pytest.raises(SolverError, match="swung|diverge|step size"):
        m.advance(0.35, (0.0, 100.0, 100.0))   # 10 g: the ropes swing over
    assert m.get_state() == before


def test_state_round_trip_is_bit_exact():
    m = CraneModel(BASE.replace(equilibrium=False, theta_x1=0.05, theta_x2=0.05))
    m.advance(2.0, (0.01, 0.0, 0.0))
    saved = m.get_state()
    m.advance(3.0, (0.02, 0.0, 0.0))
    first = m.outputs()
    m.set_state(saved)
    m.advance(3.0, (0.02, 0.0, 0.0))
    assert np.array_equal(m.outputs(), first)
    with pytest.raises(ValueError):
        m.set_state(saved[:-1])


def test_parameter_table_covers_every_field():
    from crane.parameters import PARAMETERS
    assert [s.attr for s in PARAMETERS] == list(Parameters.__dataclass_fields__)
    assert Parameters.from_fmi({s.name: s.start for s in PARAMETERS}) == Parameters()


def test_drive_kinematics_of_piecewise_constant_accelerations():
    from crane import drive_range, drive_states
    x, v = drive_states(1.0, 0.5, [0.2, 0.2, -0.4], 0.5)
    t = 1.0   # after two steps at 0.2 m/s2
    assert x[2] == pytest.approx(1.0 + 0.5 * t + 0.1 * t * t) and v[2] == pytest.approx(0.7)
    assert x[3] == pytest.approx(x[2] + 0.7 * 0.5 - 0.2 * 0.25) and v[3] == pytest.approx(0.5)
    lo, hi = drive_range(1.0, -1.0, 1.0, 3.0)   # turns at t = 1 s at x = 0.5 m
    assert (lo, hi) == (pytest.approx(0.5), pytest.approx(2.5))


def test_a_coasting_trolley_is_said_to_run_off_by_its_speed():
    """At constant speed (input 0) the trolley's own speed carries it off: the message says
    so, with the time it reaches the end (x = 6.5 + 0.5 t reaches 10.5 m at t = 8 s)."""
    m = CraneModel(BASE)
    for k in range(100):   # 1 s at 0.5 m/s2 on trolley 2: 0.5 m/s, x = 6.75 m
        m.advance((k + 1) * 0.01, (0.0, 0.0, 0.5 if k < 100 else 0.0))
    t0 = m.t
    with pytest.raises(InputError) as info:
        m.advance(t0 + 10.0, (0.0, 0.0, 0.0))
    text = str(info.value)
    assert "trolley2 leaves the girder at t = 8.5 s" in text, text
    assert "moves at 0.5 m/s toward the end x = 10.5 m" in text and "trolley2.a = 0" in text
    assert "keeps its speed" in text and "drives" not in text
    assert m.t == t0
