"""No crane is slow without a word: a cargo without tilt inertia is warned about.

The fuzzed parameter set of issue 19 (cargo.J = 0 on a light rope) ran 5 s in 35 s with no
warning. Its stiffest mode, at 8.7e4 rad/s, is the cargo's tilt, which with cargo.J = 0 has
only the ropes' mass to move; with the inertia of a uniform bar it is at 641 rad/s. The core
warns at initialization (validity.c, tilt_inertia_warning), naming cargo.J, the frequency,
the steps and evaluations per simulated second it costs and the frequency with a bar's
inertia; CraneModel issues it as a RangeWarning, the FMUs log it at initialization.
"""
from __future__ import annotations

import warnings

import pytest

import crane

FUZZED = {"cargo.J": 0.0, "rope.mu": 8.1e-5, "rope1.EA": 4.5e5, "rope.modes": 1, "girder.L": 7.884,
          "girder.EIv": 1658, "girder.modes": 2, "girder.y0": -27.15, "trolley1.m": 0.427,
          "trolley1.x0": 2.025, "trolley2.x0": 2.494, "rope1.l": 1.0513, "rope2.l": 1.0513,
          "cargo.d": 0.473, "cargo.m": 11.14, "init.thetaY1": -0.0687, "init.thetaX2": 0.0709,
          "init.thetaY2": 0.0505}
WORDS = ("cargo.J = 0 kg.m2", "8.71e+04 rad/s", "model evaluations per simulated second",
         "cargo.J = cargo.m cargo.d^2 / 12 = 0.208 kg.m2", "641 rad/s")


def range_warnings(fmi_parameters) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        crane.CraneModel(crane.Parameters.from_fmi(fmi_parameters))
    return [str(w.message) for w in caught if issubclass(w.category, crane.RangeWarning)]


def test_the_fuzzed_crane_of_the_issue_is_warned_about_naming_cargo_J():
    texts = range_warnings(FUZZED)
    assert len(texts) == 1, texts
    for words in WORDS:
        assert words in texts[0], (words, texts[0])
    # the estimate is the core's own: its highest frequency over the explicit method's limit
    solver = crane.Equations(crane.Parameters.from_fmi(FUZZED)).solver()
    assert solver["omega_max"] == pytest.approx(8.71e4, rel=1e-3)


@pytest.mark.parametrize("changes", [
    {"cargo.J": 0.7875},                       # the fuzzed crane with the lab cargo's inertia
    {"cargo.J": 11.14 * 0.473 ** 2 / 12},      # ... with a uniform bar's
])
def test_the_same_crane_with_a_tilt_inertia_is_not(changes):
    assert range_warnings({**FUZZED, **changes}) == []


def test_a_cargo_without_tilt_inertia_on_a_crane_that_stays_fast_is_not():
    """The lab crane with cargo.J = 0: its stiffest mode (371 rad/s) is slow enough."""
    assert range_warnings({"cargo.J": 0.0}) == []


def test_the_standalone_fmu_warns_at_initialization(standalone_fmu, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.simulation import apply_start_values, instantiate_fmu

    from support.fmi import LOG, logged, route_fmi2_log

    route_fmi2_log()
    md = read_model_description(str(standalone_fmu))
    slave = instantiate_fmu(extract(str(standalone_fmu), str(tmp_path)), md)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    assert apply_start_values(slave, md, FUZZED) == {}
    LOG.clear()
    assert slave.exitInitializationMode() == 1   # fmi2Warning
    for words in WORDS:
        assert words in logged(1), (words, logged())
    slave.terminate()
    slave.freeInstance()
