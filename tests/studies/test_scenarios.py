"""The paper's scenarios through the FMU with fmpy: loading, running, the findings, errors.

All seven shipped scenarios run in full (60 s, every variant and reference: 27 runs) once per
session through the FMU with fmpy on all cores (about 15-30 s on two cores); the findings
tests assert on the measured quantities of those runs. A selection of runs is cross-checked
against the model's direct solve (``crane.simulate``).

The findings are data (``crane_scenarios.findings``): each test below asserts its finding's
criterion on the measured quantities with the finding's own limits, and adds checks of its
own. Findings that the model does not reproduce (``reproduced=False``) are marked
``xfail(strict=True)`` with the finding's explanation as the reason; they are not weakened.
"""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

import crane
from crane.outputs import INPUT_NAMES, OUTPUT_NAMES
from crane import profiles
from crane_scenarios import cli
from crane_scenarios.common import drives
from crane_scenarios.paper import findings, report, runner
from crane_scenarios.paper.metrics import measure
from crane_scenarios.common.scenario import ScenarioError, load, load_all

from support import ROOT  # noqa: E402
# the paper's scenarios (scenarios/industrial.toml, the real crane, is tested in test_sweep.py)
NAMES = ["case1", "case2", "case3", "case4", "case5", "case6", "validation"]
SCENARIO_FILES = [ROOT / "scenarios" / f"{name}.toml" for name in NAMES]
NOT_REPRODUCED = {f.id for f in findings.FINDINGS if not f.reproduced}


def limit(finding_id: str, name: str) -> float:
    """A threshold of a finding's criterion: the number the report states."""
    return findings.BY_ID[finding_id].limits[name]


def not_reproduced(finding_id: str):
    """xfail(strict) with the finding's recorded explanation."""
    f = findings.BY_ID[finding_id]
    assert not f.reproduced, f"{finding_id} is recorded as reproduced"
    return pytest.mark.xfail(strict=True, reason=f"{finding_id} not reproduced: {f.explanation}")


# --------------------------------------------------------------------------- the full run

@pytest.fixture(scope="session")
def outcome(tmp_path_factory, crane_fmu):
    out = tmp_path_factory.mktemp("scenarios") / "results"
    return runner.run(load_all(SCENARIO_FILES), out=out, fmu=crane_fmu, progress=lambda msg: None)


@pytest.fixture(scope="session")
def m(outcome):
    """scenario name -> {run id: RunMetrics}"""
    return {name: metrics for name, (_, metrics) in outcome.measured.items()}


def variants(outcome, name):
    """RunMetrics of the variants of a scenario, by increasing value."""
    scenario, metrics = outcome.measured[name]
    return sorted((metrics[r.id] for r in scenario.variants), key=lambda x: x.value)


def reference(outcome, name):
    scenario, metrics = outcome.measured[name]
    return metrics[scenario.reference.id]


# --------------------------------------------------------------------------- files and runs

def test_the_seven_scenarios_are_shipped():
    shipped = sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))
    assert shipped == sorted([*NAMES, "industrial"])


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=NAMES)
def test_scenario_loads(path):
    s = load(path)
    assert len(s.variants) == 3
    assert s.duration == 60.0 and s.step == 0.01
    assert (s.reference is None) == (s.name == "validation")
    assert s.figures
    for r in s.runs:
        r.parameters().validate()


ONE_PARAMETER = """
[scenario]
duration = 1.0
step = 0.01
[parameters]
"cargo.m" = 2.0
[initial]
state = "equilibrium"
[vary]
name = "EA"
values = [1.0e4, 2.0e4]
parameters = ["rope1.EA"]
[drive.girder]
profile = "trapezoid"
v_max = 0.1
t0 = 0.0
t1 = 0.5
t2 = 0.5
t3 = 1.0
"""


def test_a_scenario_names_only_what_differs(tmp_path):
    """A file naming one parameter: every other one is the table's start value, and the
    report lists the whole set of every run."""
    path = tmp_path / "one.toml"
    path.write_text(ONE_PARAMETER)
    s = load(path)
    assert [r.value for r in s.runs] == [1.0e4, 2.0e4]
    for r in s.runs:
        named = {"cargo.m": 2.0, "rope1.EA": r.value, "init.equilibrium": True}
        values = r.parameters().to_fmi()
        assert values == {spec.name: named.get(spec.name, spec.start) for spec in crane.PARAMETERS}
    table = report.parameter_table(s)
    for spec in crane.PARAMETERS:
        row = next(line for line in table if line.startswith(f"| `{spec.name}` |"))
        cells = [c.strip().strip("*") for c in row.strip("|").split("|")][2:]
        expected = [spec.start] + [r.parameters().to_fmi()[spec.name] for r in s.runs]
        assert cells == [str(v).lower() if isinstance(v, bool) else f"{v:g}" for v in expected]
    assert "| `cargo.m` | kg | 1.05 | **2** | **2** |" in table


def test_a_registered_profile_runs_in_a_scenario(tmp_path, crane_fmu):
    """A drive profile is one registered function: a scenario file can use it at once, and
    the FMU's drive speed is that profile at every communication point."""
    @profiles.profile("cosine_ramp")
    def cosine_ramp(v_max, t_ramp):
        """(1 - cos) ramp from rest to v_max over [0, t_ramp], then constant (m/s, s)."""
        if not t_ramp > 0:
            raise profiles.ProfileError("t_ramp", f"must be > 0, got {t_ramp:g}")
        return lambda t: v_max * (0.5 - 0.5 * math.cos(math.pi * min(max(t, 0.0), t_ramp) / t_ramp))

    try:
        text = re.sub(r'profile = "trapezoid".*?t3 = 60.0', 'profile = "cosine_ramp"\nv_max = 0.1\nt_ramp = 1.5',
                      _short(tmp_path).read_text(), flags=re.S)
        path = tmp_path / "ramp.toml"
        path.write_text(text.replace('name = "short"', 'name = "ramp"'))
        with pytest.raises(ScenarioError, match=r"\[drive.girder\] t_ramp: must be > 0"):
            load(_write(tmp_path / "bad_ramp.toml", text.replace("t_ramp = 1.5", "t_ramp = 0.0")))
        done = runner.run(load_all([path]), out=tmp_path / "out", fmu=crane_fmu, progress=lambda msg: None)
    finally:
        del profiles.PROFILES["cosine_ramp"]
    v = cosine_ramp(0.1, 1.5)
    for result in done.results["ramp"].values():
        speed = [v(t) for t in result["time"]]
        np.testing.assert_allclose(result["girder.speed"], speed, rtol=0, atol=1e-12)
        assert result["girder.speed"][-1] == pytest.approx(0.1, rel=1e-12)


def _write(path, text):
    path.write_text(text)
    return path


def test_mp_varies_cargo_mass_and_inertia_together():
    for name in ("case5", "case6"):
        s = load(ROOT / "scenarios" / f"{name}.toml")
        for r in s.variants:
            mp = r.value * 0.4 * 10.5
            assert r.start_values["cargo.m"] == pytest.approx(mp)
            assert r.start_values["cargo.J"] == pytest.approx(mp * 3.0 ** 2 / 12)


@pytest.mark.parametrize("name", NAMES)
def test_every_run_went_through_the_fmu(outcome, name):
    scenario, _ = outcome.measured[name]
    folder = outcome.out / name
    for r in scenario.runs:
        res = outcome.results[name][r.id]
        assert len(res) == 6001
        assert res["time"][0] == 0.0 and res["time"][-1] == pytest.approx(60.0)
        assert set(OUTPUT_NAMES) <= set(res.dtype.names)
        assert np.isfinite(np.column_stack([res[n] for n in OUTPUT_NAMES])).all()
        assert np.abs(res["constraintResidual"]).max() < 1e-9
        back = read_csv(folder / f"{r.id}.csv")  # fmpy's reader: the CSV holds every double
        assert back.dtype.names == res.dtype.names
        for n in res.dtype.names:
            np.testing.assert_array_equal(back[n], res[n], err_msg=n)
    for f in scenario.figures:
        png = folder / f.file
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_output_folder_report_and_manifest(outcome):
    report = (outcome.out / "report.md").read_text()
    manifest = json.loads((outcome.out / runner.MANIFEST).read_text())
    assert set(manifest["scenarios"]) == set(NAMES)
    for f in findings.FINDINGS:
        assert f"**{f.id}." in report
    for name in NAMES:
        scenario, _ = outcome.measured[name]
        for fig in scenario.figures:
            assert f"]({name}/{fig.file})" in report
    assert not list(outcome.out.parent.glob(".results.partial-*"))


def _gif_frames(path: Path) -> tuple[int, list[int]]:
    from PIL import Image

    with Image.open(path) as im:
        durations = []
        for k in range(im.n_frames):
            im.seek(k)
            durations.append(im.info["duration"])
        return im.n_frames, durations


def test_the_report_shows_case1_in_motion(outcome):
    gif = outcome.out / "case1" / "animation.gif"
    assert "](case1/animation.gif)" in (outcome.out / "report.md").read_text()
    frames, durations = _gif_frames(gif)
    assert frames == runner.ANIMATION["fps"] * runner.ANIMATION["duration"]
    assert set(durations) == {1000 / runner.ANIMATION["fps"]}


@pytest.mark.parametrize("fps, duration, window", [(4, 2.5, ()), (10, 1.0, ("--start", "30", "--end", "40"))])
def test_animate_command_writes_the_requested_frames(outcome, tmp_path, capsys, fps, duration, window):
    """``crane-scenarios animate NAME``: a run of the report by its name; as many frames as
    fps x duration, each shown 1/fps s, every one different (the time stamp moves)."""
    gif = tmp_path / "case1.gif"
    rc = cli.main(["animate", "case1/EA_2.8e2", "--results", str(outcome.out), "--fps", str(fps),
                   "--duration", str(duration), "--out", str(gif), *window])
    assert rc == 0, capsys.readouterr().err
    assert gif.stat().st_size > 10_000
    frames, durations = _gif_frames(gif)
    assert frames == round(fps * duration)
    assert set(durations) == {1000 / fps}
    assert "frames" in capsys.readouterr().err   # the progress bar


def test_animate_command_names_what_is_wrong(outcome, tmp_path, capsys):
    assert cli.main(["animate", "case1/nothing", "--results", str(outcome.out)]) == 1
    err = capsys.readouterr().err
    assert "no run 'case1/nothing'" in err and "case1/EA_2.8e2" in err
    assert cli.main(["animate", "case1/EA_2.8e2", "--results", str(outcome.out),
                     "--start", "70"]) == 1
    assert "empty time window" in capsys.readouterr().err
    assert cli.main(["animate", "case1/EA_2.8e2", "--results", str(outcome.out),
                     "--out", str(tmp_path / "x.png")]) == 1
    assert ".gif or .mp4" in capsys.readouterr().err


def test_animation_geometry_comes_from_the_scenario(tmp_path):
    """Span and lug distance are read from the run's scenario file through the manifest (the
    industrial crane's differ from the baseline's), or from the closed-loop scenario of the
    run's folder, else they are the baseline's."""
    from crane_scenarios.cli import run_geometry
    from crane_scenarios.closed_loop import scenarios as closed_loop
    from crane_scenarios.common.animate import Geometry

    path = ROOT / "scenarios" / "industrial.toml"
    run = load(path).variants[0]
    (tmp_path / "industrial").mkdir()
    (tmp_path / runner.MANIFEST).write_text(json.dumps({"scenarios": {"industrial": {"file": str(path)}}}))
    want = run.parameters()
    assert (want.L, want.d) != (crane.Parameters().L, crane.Parameters().d)
    assert run_geometry(tmp_path / "industrial" / f"{run.id}.csv") == Geometry(want.L, want.d)
    assert run_geometry(tmp_path / "elsewhere" / "x.csv") == Geometry(crane.Parameters().L, crane.Parameters().d)
    soft = closed_loop.run_parameters(tmp_path / "girder_travel" / "soft_girder_lqr-elastic.csv")
    assert soft["girder.EIw"] == 1.5e3 and soft["rope1.EA"] == crane.Parameters().EA1
    assert closed_loop.run_parameters(tmp_path / "girder_travel" / "nothing_lqr.csv") is None


def test_report_verdicts(outcome):
    verdicts = {f.id: r.holds for f, r in outcome.findings}
    assert None not in verdicts.values()
    assert {k for k, v in verdicts.items() if not v} == NOT_REPRODUCED == {"G5", "T3", "T5", "S2"}
    report_text = (outcome.out / "report.md").read_text()
    for f in findings.FINDINGS:  # the criterion the report states is the finding's, with its limits
        assert f"*Criterion:* {f.criterion_text}" in report_text
        assert "{" not in f.criterion_text
        if not f.reproduced:
            assert f"*Why:* {f.explanation}" in report_text


# --------------------------------------------------------------------------- FMU = direct solve

def test_input_table_holds_each_steps_acceleration():
    """fmpy applies the input at the start of each communication step; at t_k the table
    must give exactly a(t_k), the acceleration the direct solve holds over [t_k, t_k + dt]."""
    from fmpy.simulation import Input

    s = load(ROOT / "scenarios" / "case2.toml")
    table = drives.input_signal(s.drive, s.duration, s.step)
    accel = drives.accelerations(s.drive, s.step)
    t = table["time"]
    values = np.stack([table[n] for n in INPUT_NAMES])
    for k in (0, 1, 1499, 1500, 1501, 3000, 4499, 4500, 5999):
        tk = k * s.step  # fmpy's communication points: start + n * output_interval
        got, _ = Input.interpolate(time=tk, t=t, table=values, after_event=True)
        assert tuple(got) == accel(tk)
    assert accel(1499 * s.step)[1] == pytest.approx(0.133 / 15)
    assert accel(4500 * s.step)[1] == pytest.approx(-0.133 / 15)


@pytest.mark.parametrize("name,run", [("case1", 0), ("case2", 2), ("case4", 0), ("case6", 2),
                                      ("validation", 2), ("case3", "reference")])
def test_fmu_run_equals_direct_solve(outcome, name, run):
    scenario, _ = outcome.measured[name]
    r = scenario.reference if run == "reference" else scenario.variants[run]
    direct = crane.simulate(r.parameters(), scenario.duration, scenario.step,
                            drives.accelerations(scenario.drive, scenario.step))
    fmu = outcome.results[name][r.id]
    np.testing.assert_array_equal(fmu["time"], direct["time"])
    for n in OUTPUT_NAMES:
        np.testing.assert_allclose(fmu[n], direct[n], rtol=0, atol=1e-6, err_msg=n)


# --------------------------------------------------------------------------- girder travel

def assert_z_period_and_amplitude_grow(vs):
    """The three runs' z period and amplitude both increase strictly, in this order."""
    periods = [v.z_period for v in vs]
    amps = [v.z_amplitude for v in vs]
    assert periods[0] < periods[1] < periods[2], periods
    assert amps[0] < amps[1] < amps[2], amps


def test_G1_cargo_y_oscillates_about_the_inelastic_curve(outcome):
    for name in ("case1", "case3", "case5"):
        for v in variants(outcome, name):
            assert v.along == "cargo.y"
            assert v.along_deviation_crossings >= limit("G1", "crossings"), (name, v.label)
            assert abs(v.along_deviation_mean) <= limit("G1", "mean") * v.along_deviation_rms, (name, v.label)
            assert v.along_deviation_max < 0.01  # millimetres, not a drift


def test_G2_stiff_free_swing_has_constant_amplitude(outcome):
    for name in ("case1", "case3"):
        stiff = variants(outcome, name)[-1]
        assert stiff.free_angle == "thetaX"
        assert stiff.free_modulation < limit("G2", "modulation"), (name, stiff.free_modulation)
        assert stiff.free_period == pytest.approx(reference(outcome, name).free_period, rel=0.01)


def test_G3_stiff_forced_swing_follows_accelerate_cruise_decelerate(outcome):
    for name in ("case1", "case3"):
        stiff = variants(outcome, name)[-1]
        assert stiff.forced_angle == "thetaY"
        assert stiff.quasi_static == pytest.approx((-0.133 / 15 / 9.81, 0.133 / 15 / 9.81))
        assert findings.follows_drive(stiff, findings.BY_ID["G3"].limits), (name, stiff.forced_means)


def test_G4_case1_z_period_and_amplitude_grow_as_EA_decreases(outcome):
    vs = variants(outcome, "case1")[::-1]          # EA = 2.8e4, 2.8e3, 2.8e2
    assert [v.value for v in vs] == [2.8e4, 2.8e3, 2.8e2]
    assert_z_period_and_amplitude_grow(vs)
    # the two period estimates agree (one dominant oscillation)
    for v in vs:
        assert v.z_period_crossings == pytest.approx(v.z_period, rel=0.005)
    # for scale: the paper gives 3.50-3.62 m for EA = 2.8e4 N (the report's G4)
    assert 3.48 < vs[0].z_min < 3.51 and 3.60 < vs[0].z_max < 3.66


@not_reproduced("G5")
def test_G5_EA_280_modulates_the_free_swing(outcome):
    vs = variants(outcome, "case1")
    soft, stiff = vs[0], vs[-1]
    assert soft.free_modulation >= limit("G5", "factor") * stiff.free_modulation
    assert soft.free_modulation >= limit("G5", "modulation")


def test_G5_modulation_comes_from_the_girder(outcome):
    """The explanation given for G5: the modulation tracks the girder's softness."""
    ea = [v.free_modulation for v in variants(outcome, "case1")]
    assert max(ea) - min(ea) < 0.005
    ei = [v.free_modulation for v in variants(outcome, "case3")]   # EI 1.5e3, 4.5e3, 4.5e4
    assert ei[0] > ei[1] > ei[2] and ei[2] < 0.005


def test_G6_case3_z_period_and_amplitude_grow_as_EI_decreases(outcome):
    assert_z_period_and_amplitude_grow(variants(outcome, "case3")[::-1])


def test_G7_EI_1500_changes_amplitude_and_period_of_both_swings(outcome):
    vs = variants(outcome, "case3")
    soft, stiff = vs[0], vs[-1]
    assert soft.value == 1.5e3
    amplitude, period = limit("G7", "amplitude"), limit("G7", "period")
    assert abs(soft.free_amplitude / stiff.free_amplitude - 1) >= amplitude
    assert abs(soft.free_period / stiff.free_period - 1) >= period
    assert abs(soft.forced_peak_to_peak / stiff.forced_peak_to_peak - 1) >= amplitude
    assert abs(soft.forced_period / stiff.forced_period - 1) >= period
    # the directions the paper reports: theta_x period shorter, theta_y period longer
    assert soft.free_period < stiff.free_period and soft.forced_period > stiff.forced_period


def test_G8_case5_heavier_cargo_longer_z_period_and_larger_amplitude(outcome):
    assert_z_period_and_amplitude_grow(variants(outcome, "case5"))


def test_G9_case5_thetaX_insensitive_to_Mp(outcome):
    vs = variants(outcome, "case5")
    a = [v.free_amplitude for v in vs]
    p = [v.free_period for v in vs]
    assert findings.spread(a) < limit("G9", "spread"), a
    assert findings.spread(p) < limit("G9", "spread"), p


# --------------------------------------------------------------------------- trolley traverse

def test_T1_elastic_effect_on_thetaX_smaller_in_traverse(outcome):
    for g, t in (("case1", "case2"), ("case3", "case4"), ("case5", "case6")):
        for vg, vt in zip(variants(outcome, g), variants(outcome, t)):
            assert vg.value == vt.value
            assert vt.theta_deviation["thetaX"] < vg.theta_deviation["thetaX"], (g, vg.label)
            assert vt.z_amplitude < vg.z_amplitude, (g, vg.label)


def test_T2_traverse_thetaX_follows_accelerate_cruise_decelerate(outcome):
    for name in ("case2", "case4", "case6"):
        for v in variants(outcome, name):
            assert v.forced_angle == "thetaX"
            assert findings.follows_drive(v, findings.BY_ID["T2"].limits), (name, v.label, v.forced_means)


@not_reproduced("T3")
def test_T3_case4_EI_has_little_influence_on_the_swing(outcome):
    assert max(findings.swing_spreads(variants(outcome, "case4"))) < limit("T3", "spread")


def test_T3_holds_for_the_two_stiffer_girders(outcome):
    assert max(findings.swing_spreads(variants(outcome, "case4")[1:])) < limit("T3", "spread")


def test_T4_case6_Mp_has_little_influence_on_the_swing(outcome):
    assert max(findings.swing_spreads(variants(outcome, "case6"))) < limit("T4", "spread")


@not_reproduced("T5")
def test_T5_case6_z_vibration_very_small(outcome):
    for g, t in zip(variants(outcome, "case5"), variants(outcome, "case6")):
        assert t.z_amplitude <= limit("T5", "ratio") * g.z_amplitude


def test_T5_case6_z_vibration_is_centimetres(outcome):
    """What the model gives instead."""
    for v in variants(outcome, "case6"):
        assert 0.02 < v.z_amplitude < 0.12


# --------------------------------------------------------------------------- validation

def test_V1_validation_free_swing_constant_amplitude(outcome):
    scenario, _ = outcome.measured["validation"]
    for v in variants(outcome, "validation"):
        assert v.free_modulation < limit("V1", "modulation")
        assert v.free_amplitude == pytest.approx(scenario.parameters["init.thetaX1"], rel=0.01)


def test_V2_validation_forced_swing_follows_the_drive(outcome):
    for v in variants(outcome, "validation"):
        assert v.forced_angle == "thetaY"
        assert findings.follows_drive(v, findings.BY_ID["V2"].limits), (v.label, v.forced_means)


def test_V3_validation_period_grows_like_a_simple_pendulum(outcome):
    vs = variants(outcome, "validation")
    assert [v.rope_length for v in vs] == [3.5, 5.25, 10.5]
    periods = [v.free_period for v in vs]
    assert periods[0] < periods[1] < periods[2]
    for v in vs:
        assert v.free_period == pytest.approx(2 * math.pi * math.sqrt(v.rope_length / v.g),
                                              rel=limit("V3", "pendulum"))


# --------------------------------------------------------------------------- both ropes

def test_S1_both_ropes_same_angles_in_girder_travel(outcome, m):
    for name in ("case1", "case3", "case5", "validation"):
        for v in m[name].values():
            assert max(v.theta_x_difference, v.theta_y_difference) < limit("S1", "difference"), (name, v.label)


@not_reproduced("S2")
def test_S2_both_ropes_same_angles_in_traverse(m):
    for name in ("case2", "case4", "case6"):
        for v in m[name].values():
            assert max(v.theta_x_difference, v.theta_y_difference) < limit("S2", "difference"), (name, v.label)


def test_S2_differences_vanish_on_the_stiff_girder(outcome):
    stiff = variants(outcome, "case4")[-1]
    assert stiff.theta_x_difference < 0.01 and stiff.theta_y_difference < 0.01
    assert reference(outcome, "case4").theta_y_difference < 1e-6


# --------------------------------------------------------------------------- bad scenario files

GOOD = (ROOT / "scenarios" / "case1.toml").read_text()
PARAMETERS = "[parameters]\n"  # case1 names no parameter: the bad ones go after this header


def _bad(tmp_path, old, new, name="bad.toml"):
    assert old in GOOD, old
    path = tmp_path / name
    path.write_text(GOOD.replace(old, new, 1))
    return path


@pytest.mark.parametrize("old,new,match", [
    (PARAMETERS, PARAMETERS + '"rope.muu" = 0.005\n', r'\[parameters\] "rope.muu": unknown parameter'),
    (PARAMETERS, PARAMETERS + '"girder.L" = "long"\n', r'\[parameters\] "girder.L": must be a finite number'),
    (PARAMETERS, PARAMETERS + '"girder.modes" = 2.5\n', r'"girder.modes": must be an integer'),
    (PARAMETERS, PARAMETERS + '"girder.L" = -1.0\n', r'\[parameters\] "girder.L".*\[0.1, 1000\] m'),
    (PARAMETERS, PARAMETERS + '"girder.L" = nan\n', r'\[parameters\] "girder.L".*finite'),
    (PARAMETERS, PARAMETERS + '"cargo.d" = 10.0\n', r'\[parameters\] "cargo.d".*cannot hang'),
    ('thetaX1 = 0.05', 'thetaX1 = 2.0', r'\[initial\] thetaX1: .*\[-1.5, 1.5\] rad'),
    ('[initial]\n', '[initial]\n"init.thetaX1" = 0.1\n', r"\[initial\]: unknown key 'init.thetaX1'"),
    ('state = "undeformed"', 'state = "relaxed"', r"\[initial\] state: must be one of"),
    ('profile = "trapezoid"', 'profile = "sine"', r"\[drive.girder\] profile: must be one of"),
    ('t1 = 15.0', 't1 = -15.0', r"\[drive.girder\] t0..t3: times must satisfy"),
    ('v_max = 0.133   # m/s', 'vmax = 0.133', r"\[drive.girder\]: unknown key 'vmax'"),
    ('t3 = 60.0', '', r"\[drive.girder\]: missing key 't3'"),
    ('v_max = 0.133   # m/s', 'v_max = "fast"', r"\[drive.girder\] v_max: must be a finite number"),
    ('[drive.girder]', '[drive.bridge]', r"\[drive\]: unknown key 'bridge'"),
    ('parameters = ["rope1.EA", "rope2.EA"]', 'parameters = ["rope1.EA", "rope3.EA"]',
     r'\[vary\] parameters "rope3.EA": unknown parameter'),
    ('values = [2.8e4, 2.8e3, 2.8e2]', 'values = [2.8e4, -2.8e3, 2.8e2]', r'\[vary\].*"rope1.EA".*\[1, 1e\+13\] N'),
    ('values = [2.8e4, 2.8e3, 2.8e2]', 'values = []', r"\[vary\] values: must be a non-empty list"),
    ('outputs = ["cargo.z"]', 'outputs = ["cargo.height"]', r'\[\[figure\]\] #2 outputs "cargo.height": unknown output'),
    ('kind = "trajectory"', 'kind = "polar"', r"\[\[figure\]\] #1 kind: must be one of"),
    ('zoom = [30.0, 33.0]', 'zoom = [33.0, 30.0]', r"\[\[figure\]\] #2 zoom"),
    ('duration = 60.0', 'duration = 60.005', r"\[scenario\] step: duration .* whole number of steps"),
    ('step = 0.01 ', 'stepsize = 0.01 ', r"\[scenario\]: unknown key 'stepsize'"),
    ('[reference]', '[referenc]', r"top level: unknown key 'referenc'"),
])
def test_bad_scenario_names_the_key(tmp_path, old, new, match):
    with pytest.raises(ScenarioError, match=match) as e:
        load(_bad(tmp_path, old, new))
    assert str(e.value).startswith("bad.toml: ")


def test_mp_table_needs_one_value_per_variant(tmp_path):
    text = (ROOT / "scenarios" / "case5.toml").read_text().replace(
        '"cargo.J" = [0.315, 0.7875, 1.575]', '"cargo.J" = [0.315, 0.7875]')
    (tmp_path / "mp.toml").write_text(text)
    with pytest.raises(ScenarioError, match=r'\[vary.parameters\] "cargo.J": must be a list of 3 values'):
        load(tmp_path / "mp.toml")


def test_adams_steps_are_checked(tmp_path):
    text = (ROOT / "scenarios" / "validation.toml").read_text()
    bad = text.replace("[45.0, 0.0, 60.0, -0.133]", "[45.0, 0.0, 60.0]")
    (tmp_path / "v.toml").write_text(bad)
    with pytest.raises(ScenarioError, match=r"\[drive.girder\] steps\[1\]: must be a list of four numbers"):
        load(tmp_path / "v.toml")
    bad = text.replace("[0.0, 0.0, 15.0, 0.133]", "[0.0, 0.05, 15.0, 0.133]")
    (tmp_path / "v.toml").write_text(bad)
    with pytest.raises(ScenarioError, match=r"\[drive.girder\]: the velocity at t = 0 must be 0"):
        load(tmp_path / "v.toml")


def test_trolleys_must_stay_on_the_girder(tmp_path):
    text = (ROOT / "scenarios" / "case2.toml").read_text().replace("v_max = 0.133", "v_max = 0.2")
    (tmp_path / "far.toml").write_text(text)
    with pytest.raises(ScenarioError, match=r"\[drive.trolleys\]: trolley2 would reach x = .* off the girder"):
        load(tmp_path / "far.toml")


def test_not_toml(tmp_path):
    (tmp_path / "x.toml").write_text("[scenario\nduration = 60")
    with pytest.raises(ScenarioError, match="x.toml: not valid TOML"):
        load(tmp_path / "x.toml")


def test_duplicate_scenario_names(tmp_path):
    (tmp_path / "a.toml").write_text(GOOD.replace("[scenario]\n", '[scenario]\nname = "same"\n'))
    (tmp_path / "b.toml").write_text(GOOD.replace("[scenario]\n", '[scenario]\nname = "same"\n'))
    with pytest.raises(ScenarioError, match="'same' is also the name of a.toml"):
        load_all([tmp_path / "a.toml", tmp_path / "b.toml"])


# --------------------------------------------------------------------------- CLI and output folder

def _short(tmp_path, name="short"):
    """case1 cut to 2 s: a quick scenario for the CLI tests."""
    text = GOOD.replace("duration = 60.0", "duration = 2.0").replace("zoom = [30.0, 33.0]", "zoom = [1.0, 2.0]")
    text = text.replace("[scenario]\n", f'[scenario]\nname = "{name}"\n')
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def test_cli_bad_file_gives_error_and_no_output(tmp_path, capsys, crane_fmu):
    bad = _bad(tmp_path, PARAMETERS, PARAMETERS + '"rope.muu" = 0.005\n')
    out = tmp_path / "out"
    assert cli.main(["run", str(_short(tmp_path)), str(bad), "--out", str(out), "--fmu", str(crane_fmu),
                     "-q"]) == 2
    err = capsys.readouterr().err
    assert 'bad.toml: [parameters] "rope.muu": unknown parameter' in err
    assert not out.exists()
    assert not list(tmp_path.glob(".out*"))


def test_cli_run_writes_a_complete_folder(tmp_path, capsys, crane_fmu):
    out = tmp_path / "out"
    assert cli.main(["run", str(_short(tmp_path)), "--out", str(out), "--fmu", str(crane_fmu)]) == 0
    captured = capsys.readouterr()
    assert "[4/4] short" in captured.err and "wrote" in captured.out
    assert (out / "report.md").is_file() and (out / runner.MANIFEST).is_file()
    assert len(list((out / "short").glob("*.csv"))) == 4
    assert len(list((out / "short").glob("*.png"))) == 5
    assert not list(tmp_path.glob(".out.*"))
    # a second run replaces the folder as a whole
    assert cli.main(["run", str(_short(tmp_path, "other")), "--out", str(out), "--fmu", str(crane_fmu),
                     "-q"]) == 0
    assert not (out / "short").exists() and (out / "other").is_dir()


@pytest.mark.skipif(__import__("multiprocessing").get_start_method() != "fork",
                    reason="the patched run function reaches the workers only when they fork")
def test_failed_run_leaves_previous_results_untouched(tmp_path, monkeypatch, crane_fmu):
    out = tmp_path / "out"
    assert cli.main(["run", str(_short(tmp_path)), "--out", str(out), "--fmu", str(crane_fmu), "-q"]) == 0
    before = sorted(p.relative_to(out) for p in out.rglob("*"))

    def broken(fmu, start_values, *args):
        if start_values.get("rope1.EA") == 2.8e2:
            raise RuntimeError("simulated FMU failure")
        return real(fmu, start_values, *args)

    real = runner.simulate_run
    monkeypatch.setattr(runner, "simulate_run", broken)  # the forked workers inherit it
    with pytest.raises(runner.RunnerError, match=r"short, EA = 2.8e2 N: the FMU run failed: simulated"):
        runner.run(load_all([_short(tmp_path)]), out=out, fmu=crane_fmu, progress=lambda msg: None)
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == before
    assert not list(tmp_path.glob(".out.*"))


def test_refuses_to_replace_a_foreign_folder(tmp_path, crane_fmu):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    from crane_scenarios.common.output import OutputError

    with pytest.raises(OutputError, match="refusing to replace it"):
        runner.run(load_all([_short(tmp_path)]), out=foreign, fmu=crane_fmu, progress=lambda msg: None)
    assert (foreign / "notes.txt").read_text() == "keep me"


def test_ensure_fmu_builds_the_default_fmu_only_when_stale(tmp_path, monkeypatch, standalone_fmu):
    """Without --fmu the runner uses the project's FMU (the standalone one), built into
    dist/ when it is missing or older than its sources, and as it is otherwise."""
    import crane_build

    from crane_scenarios.common import fmus

    monkeypatch.chdir(tmp_path)
    default = tmp_path / "dist" / fmus.CRANE
    built = []

    def build(out_dir):  # the real build is conftest's; here only where it goes
        built.append(Path(out_dir).resolve())
        default.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(standalone_fmu, default)

    monkeypatch.setattr(crane_build, "build", build)
    messages = []
    assert fmus.ensure_fmu(progress=messages.append) == default       # missing: built
    assert built == [tmp_path / "dist"] and "building the FMUs" in messages[0]
    assert fmus.ensure_fmu(progress=messages.append) == default       # fresh: used as it is
    assert len(built) == 1
    os.utime(default, (1e9, 1e9))                                     # stale: rebuilt
    assert fmus.ensure_fmu(progress=messages.append) == default and len(built) == 2
    assert fmus.ensure_fmu(standalone_fmu) == standalone_fmu          # --fmu: as given
    with pytest.raises(fmus.FmuNotFound, match="FMU not found"):
        fmus.ensure_fmu(tmp_path / "none.fmu")
    assert len(built) == 2

def test_module_entry_point_checks_all_scenarios():
    proc = subprocess.run([sys.executable, "-m", "crane_scenarios", "check", "--all"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count(": ok") == 8   # the paper's seven and the industrial crane
