"""The model's range of validity (README, "Range of validity"): just inside and just outside
each limit, the parameters give no warning / a warning (RangeWarning, and fmi2Warning in the
FMU) / an error naming the parameter; during a run the same on the deflection and strain.

Static girder deflection (two point loads on a simply supported beam): warning above 5 % of
the span, refused above 10 %. Static rope strain P(0)/EA: warning above 5 %, refused above
25 %. Swing angles: warning above 1.2 rad, the run stops at 1.5 rad.
"""
import warnings

import numpy as np
import pytest

from crane import CraneModel, Parameters, ParameterError, RangeWarning, SolverError
from support.cranes import with_strain


def static_sag(p: Parameters) -> float:
    """The largest deflection at the trolleys or mid-span under the trolleys' loads."""
    def beam(a, P, x):
        b = p.L - a
        if x > a:
            a, b, x = b, a, p.L - x
        return P * b * x * (p.L**2 - b**2 - x**2) / (6 * p.L * p.EI_w)
    loads = [((m + p.mp / 2 + p.mu_r * l) * p.g, x) for m, l, x in
             ((p.m1, p.l1, p.X1_0), (p.m2, p.l2, p.X2_0))]
    return max(sum(beam(a, P, x) for P, a in loads) for x in (p.X1_0, p.X2_0, p.L / 2))


def with_sag(ratio: float, **changes) -> Parameters:
    p = Parameters(**changes)
    return p.replace(EI_w=p.EI_w * static_sag(p) / (ratio * p.L))


def start(p: Parameters, seconds=0.0):
    """The range warnings of initializing p and running it at rest for some seconds."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = CraneModel(p)
        for k in range(int(round(seconds / 0.01))):
            m.advance((k + 1) * 0.01, (0.0, 0.0, 0.0))
    assert [str(w.message) for w in caught if w.category is RangeWarning] == m.warnings
    return m.warnings


def test_beam_formula_is_the_models_sag():
    p = Parameters(n_girder=7)
    out = CraneModel(p).output_dict()
    assert max(out["girder.w1"], out["girder.w2"], out["girder.wMid"]) == pytest.approx(
        static_sag(p), rel=2e-3)


# the quantity a constructor sets: the parameter it names, its hard limit, the warning's words
STATIC = {with_sag: ("girder.EIw", "10 %", "static deflection"),
          with_strain: ("rope1.EA", "25 %", "rope 1's static strain")}


@pytest.mark.parametrize("make, value, outcome", [
    (with_sag, 0.049, "ok"), (with_sag, 0.051, "warning"), (with_sag, 0.099, "warning"),
    (with_sag, 0.101, "error"), (with_strain, 0.049, "ok"), (with_strain, 0.051, "warning"),
    (with_strain, 0.249, "warning"), (with_strain, 0.251, "error"),
])
def test_static_limits(make, value, outcome):
    name, limit, words = STATIC[make]
    p = make(value)
    if outcome == "error":
        with pytest.raises(ParameterError) as info:
            p.validate()
        assert info.value.name == name and limit in str(info.value)
        return
    found = start(p, 0.5)
    assert len(found) == (outcome == "warning")
    if found:
        assert words in found[0] and name in found[0]


@pytest.mark.parametrize("angle, warned", [(1.19, False), (1.21, True)])
def test_initial_swing_angle(angle, warned):
    found = start(Parameters(theta_y1=angle, theta_y2=angle), 0.0)
    assert any("starts at a swing angle" in w for w in found) == warned


def test_deflection_during_the_run_warns_then_stops():
    # from the undeformed state the girder overshoots to about twice its static sag
    found = start(with_sag(0.04, equilibrium=False), 1.0)
    assert any("the girder deflects" in w for w in found), found
    assert not any("static deflection" in w for w in found)
    m = CraneModel(with_sag(0.07, equilibrium=False), warn=False)
    with pytest.raises(SolverError) as info:
        for k in range(200):
            m.advance((k + 1) * 0.01, (0.0, 0.0, 0.0))
    assert "beyond the model's limit of 10 %" in str(info.value)
    assert np.all(np.isfinite(m.outputs()))
    assert max(abs(m.output_dict()[k]) for k in ("girder.w1", "girder.wMid")) <= 0.10 * m.params.L


def test_each_warning_is_given_once():
    m = CraneModel(with_sag(0.04, equilibrium=False), warn=False)
    for k in range(300):
        m.advance((k + 1) * 0.01, (0.0, 0.0, 0.0))
    assert sum("the girder deflects" in w for w in m.warnings) == 1
