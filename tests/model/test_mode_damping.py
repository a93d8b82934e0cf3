"""modes.dampAbove: the option that adds a damping ratio of 1 to every mode of the crane above
a frequency (README, "Options that change the model"). Off by default; when on it must damp
exactly the modes above the frequency, dissipate energy and nothing else, keep the static
deflection, and leave the slow motion of the crane as it was.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from crane import Equations, Parameters, simulate
from crane.profiles import step_accelerations

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_stiff import CRANES  # noqa: E402  (the benchmark's cranes)

DT = 0.01
INDUSTRIAL_7_3 = "industrial crane, N = 7, M = 3"


def industrial(t_end, **changes):
    p, drive = CRANES[INDUSTRIAL_7_3]
    return simulate(p.replace(**changes), t_end, DT, step_accelerations(DT, girder=drive))


def test_off_by_default_and_above_every_mode_changes_nothing():
    p = Parameters(theta_x1=0.05, theta_x2=0.05)
    assert p.damp_above == 0
    accel = step_accelerations(DT, girder=CRANES["paper baseline, equilibrium start"][1])
    default = simulate(p, 3.0, DT, accel)
    above = simulate(p.replace(damp_above=1e6), 3.0, DT, accel)
    assert Equations(p.replace(damp_above=1e6)).solver()["damped"] == 0
    assert np.array_equal(default.view(float), above.view(float))


def test_damps_the_modes_above_the_frequency():
    """The count is that of the crane's modes above it; lowering it adds modes, one at a time
    between neighbouring modes' frequencies."""
    p = CRANES[INDUSTRIAL_7_3][0]
    info = [Equations(p.replace(damp_above=f)).solver() for f in (5.0, 10.0, 50.0, 200.0, 1000.0)]
    counts = [i["damped"] for i in info]
    assert counts == sorted(counts, reverse=True) and counts[0] > counts[-1] >= 0
    for f, i in zip((5.0, 10.0, 50.0, 200.0), info):
        if i["damped"]:
            assert i["damped_from"] > f
    # just below the lowest damped mode's frequency the count is the same; just above, one less
    f0 = info[1]["damped_from"]
    assert Equations(p.replace(damp_above=0.999 * f0)).solver()["damped"] == counts[1]
    assert Equations(p.replace(damp_above=1.001 * f0)).solver()["damped"] == counts[1] - 1


def test_dissipates_energy_and_keeps_the_static_deflection():
    """From the undeformed state the undamped crane drops into its static deflection and rings
    about it for ever (energy constant). With every mode above 2 Hz damped (all but the
    swings, at 0.3 Hz) the energy never rises and the vibration's share of it (the undeformed
    state's energy above that of the static equilibrium) is gone; the girder rests at its
    static deflection."""
    p = Parameters(equilibrium=False, EI_w=4.5e5, EI_v=4.5e5)
    full = simulate(p, 3.0, DT, step_accelerations(DT))
    damped = simulate(p.replace(damp_above=2.0), 3.0, DT, step_accelerations(DT))
    static = simulate(p.replace(equilibrium=True), DT, DT, step_accelerations(DT))
    assert Equations(p.replace(damp_above=2.0)).solver()["damped"] == Equations(p).n - 4
    e_full, e = full["energy"], damped["energy"]
    vibration = e[0] - static["energy"][0]
    assert vibration > 0
    # the full model keeps it, but for the stiff method's own dissipation (1e-4 of it)
    assert np.abs(e_full - e_full[0]).max() < 1e-3 * vibration
    assert np.all(np.diff(e) <= 1e-9 * vibration)
    assert e[-1] - static["energy"][0] < 1e-3 * vibration
    w_static = static["girder.wMid"][0]
    assert abs(damped["girder.wMid"][-1] - w_static) < 1e-3 * abs(w_static)
    assert np.ptp(full["girder.wMid"][-100:]) > 0.5 * abs(w_static)   # the full model rings


def test_slow_motion_unchanged_on_the_industrial_crane():
    """The 7-mode industrial crane with its modes above 10 Hz damped (all but its swings,
    bounces and girder modes 1): swing, cargo and deflection as in the full model, to the
    integrator's accuracy (measured over 60 s, benchmarks/bench_stiff.py: 3.4e-7 of the
    swing's range, 1.1e-4 of the deflection's)."""
    full = industrial(8.0)
    damped = industrial(8.0, damp_above=10.0)
    for k in ("rope1.thetaY", "rope2.thetaY", "cargo.y", "cargo.z"):
        assert np.abs(damped[k] - full[k]).max() < 1e-5 * np.ptp(full[k]) + 1e-9, k
    for k in ("girder.wMid", "girder.w1", "girder.vMid"):
        assert np.abs(damped[k] - full[k]).max() < 2e-3 * np.ptp(full[k]), k


@pytest.mark.parametrize("bad", [-1.0, float("nan"), 2e6])
def test_bad_frequency_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="modes.dampAbove"):
        Equations(Parameters(damp_above=bad))
