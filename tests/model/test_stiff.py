"""The stiff method (RADAU5, solver.method = 2), the automatic choice, and the step budget
(solver.maxSteps) of the C core, from Python.

Reference: the explicit method (DOP853) at rtol 1e-10, atol 1e-12 over the same drives.
Measured differences of the stiff method at its default tolerances (rtol 1e-7, atol 1e-9,
velocities weighted by the displacement they cause, mode by mode): swing angles <= 2.1e-9
rad, cargo position <= 3e-9 m, girder deflection <= 1e-8 m except the undamped industrial
girder's horizontal deflection (8.5e-8 m, 1.8e-4 of its range, a strict xfail below: its
undamped modes (25 to 354 Hz) ring in the reference for ever and lose amplitude to the
L-stable stiff method's dissipation at its 3-ms steps), rope tension <= 7e-4 relative
(3e-3 on the steel rope, at its 5.6-kHz axial ringing; the explicit method at its default
tolerances is off by as much there).
"""
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crane import CraneModel, Equations, Parameters, SolverError, simulate
from crane.profiles import Trapezoid, step_accelerations
from crane_scenarios.common.scenario import load_all

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_stiff import CRANES  # noqa: E402  (the benchmark's cranes)

DT = 0.01
ANGLES = ("rope1.thetaX", "rope1.thetaY", "rope2.thetaX", "rope2.thetaY")
POSITIONS = ("cargo.x", "cargo.y", "cargo.z", "girder.wMid", "girder.w1", "girder.vMid")
ROPE_03 = {"rope1.l": 0.0297, "rope.zeta": 0.98, "rope.modes": 4}


def method(p):
    return Equations(p).solver()["method"]


@pytest.mark.parametrize("name, expected", [
    ("paper baseline, equilibrium start", "explicit"),
    ("paper stiff validation crane", "stiff"),
    ("industrial crane", "stiff"),
    ("industrial crane, N = 7, M = 3", "stiff"),
    ("lab crane, steel rope", "stiff"),
    ("lab crane, steel rope, M = 3", "stiff"),
])
def test_automatic_choice(name, expected):
    assert method(CRANES[name][0]) == expected


def test_the_paper_cases_keep_the_explicit_method():
    """The bound of the automatic choice (300 1/s) sits above the paper's six cases (their
    stiffest crane: 266 1/s), which keep the explicit method and their results; its
    validation cranes (850 1/s) get the stiff method."""
    scenarios = load_all(sorted((ROOT / "scenarios").glob("case*.toml")))
    runs = [r for s in scenarios for r in s.runs]
    assert len(runs) == 24
    assert {method(r.parameters()) for r in runs} == {"explicit"}
    validation = load_all([ROOT / "scenarios" / "validation.toml"])[0].runs
    assert {method(r.parameters()) for r in validation} == {"stiff"}


def test_method_parameter_overrides_the_choice():
    p = CRANES["lab crane, steel rope"][0]
    assert method(p.replace(solver_method=1)) == "explicit"
    assert method(Parameters(solver_method=2)) == "stiff"
    assert method(Parameters.from_fmi(ROPE_03)) == "stiff"


def stiff_and_reference(name, t_end):
    p, drive = CRANES[name]
    accel = step_accelerations(DT, girder=drive)
    ref = simulate(p.replace(solver_method=1, max_steps=10**9), t_end, DT, accel,
                   rtol=1e-10, atol=1e-12)
    return simulate(p.replace(solver_method=2), t_end, DT, accel), ref


def position_error_within(got, ref, k):
    return np.abs(got[k] - ref[k]).max() < 2e-8 + 1e-4 * np.abs(ref[k]).max()


RINGING = ("industrial crane, N = 7, M = 3", "girder.vMid")   # the xfail below


@pytest.mark.parametrize("name, t_end, tension_rtol", [
    ("paper stiff validation crane", 2.0, 1e-3),
    ("industrial crane, N = 7, M = 3", 2.0, 1e-3),
    ("lab crane, steel rope", 1.0, 5e-3),
    ("lab crane, steel rope, M = 3", 0.2, 5e-3),
])
def test_stiff_method_matches_tight_reference(name, t_end, tension_rtol):
    got, ref = stiff_and_reference(name, t_end)
    for k in ANGLES:
        assert np.abs(got[k] - ref[k]).max() < 1e-8, k
    for k in POSITIONS:
        if (name, k) != RINGING:
            assert position_error_within(got, ref, k), k
    for k in ("rope1.tension", "rope2.tension"):
        assert np.abs(got[k] - ref[k]).max() < tension_rtol * np.abs(ref[k]).max(), k
    assert np.abs(got["constraintResidual"]).max() < 1e-9


@pytest.mark.xfail(strict=True, reason="8.5e-8 m, 1.8e-4 of the range: the stiff method "
                   "damps the undamped girder ringing (module docstring)")
def test_undamped_industrial_girder_ringing_matches_reference():
    got, ref = stiff_and_reference(RINGING[0], 2.0)
    assert position_error_within(got, ref, RINGING[1])


def test_paper_baseline_unchanged_by_the_choice():
    """The automatic choice gives the paper's cranes the explicit method, bit for bit."""
    p = Parameters(theta_x1=0.05, theta_x2=0.05)
    accel = step_accelerations(DT, girder=Trapezoid(0.133, 0, 15, 45, 60))
    auto = simulate(p, 5.0, DT, accel)
    explicit = simulate(p.replace(solver_method=1), 5.0, DT, accel)
    assert np.array_equal(auto.view(float), explicit.view(float))


def test_step_budget_fails_naming_the_mode_and_keeps_the_state():
    p = Parameters.from_fmi({**ROPE_03, "solver.method": 1})
    m = CraneModel(p)
    m.advance(0.0, (0.0, 0.0, 0.0))
    state, out = m.get_state(), m.outputs()
    start = time.perf_counter()
    with pytest.raises(SolverError) as info:
        m.advance(0.01, (0.01, 0.0, 0.0))
    wall = time.perf_counter() - start
    text = str(info.value)
    for words in ("solver.maxSteps = 10000", "rope 1 axial mode 4", "solver.method = 2"):
        assert words in text, text
    assert m.get_state() == state and np.array_equal(m.outputs(), out)
    assert wall < 30, wall     # a guard against a hang, not a speed measurement
    # the same crane with the automatic choice runs
    m = CraneModel(Parameters.from_fmi(ROPE_03))
    for k in range(1, 11):
        m.advance(0.01 * k, (0.01, 0.0, 0.0))
    assert np.all(np.isfinite(m.outputs()))


def test_stiff_state_round_trip_is_bit_exact():
    p, drive = CRANES["lab crane, steel rope"]
    accel = step_accelerations(DT, girder=drive)
    m = CraneModel(p)
    for k in range(50):
        m.advance((k + 1) * DT, accel(k * DT))
    saved = m.get_state()
    for k in range(50, 100):
        m.advance((k + 1) * DT, accel(k * DT))
    first = m.outputs()
    m.set_state(saved)
    for k in range(50, 100):
        m.advance((k + 1) * DT, accel(k * DT))
    assert np.array_equal(m.outputs(), first)
