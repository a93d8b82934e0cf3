"""The controller FMU AntiSwayController closing the loop around the crane FMU.

Moves: a 6-m girder travel and a 6-m trolley traverse from rest in static equilibrium, limits
0.1 m/s2 and 0.5 m/s, on the baseline crane (N = 3, M = 1), the controller designed on the
rigid crane (N = M = 0). Residual swing: max |theta| of both ropes (the move's plane) over the
20 s after arrival; arrival: the drive first within 1 cm of the target and staying there.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from crane_scenarios.closed_loop import master as closed_loop
from crane_scenarios.closed_loop import scenarios as closed_loop_scenarios
from support import ROOT
from support.fmi import route_fmi2_log

STEP = 0.01
DURATION = 45.0
LIMITS = {"limit.aGirder": 0.1, "limit.vGirder": 0.5, "limit.aTrolley": 0.1, "limit.vTrolley": 0.5}
MOVES = {
    "girder": ({}, {"target.y": 6.0}, "girder.y", 6.0, ("rope1.thetaY", "rope2.thetaY")),
    "trolley": ({"trolley1.x0": 1.0, "trolley2.x0": 3.5},
                {"target.x": 7.0, "design.trolley1.x0": 1.0, "design.trolley2.x0": 3.5},
                "trolley1.x", 7.0, ("rope1.thetaX", "rope2.thetaX")),
}
MODES = {"lqr": 1, "zvd": 2, "trapezoid": 3}

LOG: list[tuple[int, str]] = []   # (status, message) of fmpy's instances (tests/support/fmi.py)


@pytest.fixture(autouse=True)
def fmpy_log():
    return route_fmi2_log(LOG)


@pytest.fixture(scope="session")
def fmus(standalone_fmu, controller_fmu):
    """The standalone crane and controller FMUs (FMI 2.0, C, no Python at run time)."""
    return standalone_fmu, controller_fmu


def _starts(move, mode):
    crane_start, controller_start, *_ = MOVES[move]
    start = {"mode": MODES[mode], "target.x": 4.0, **LIMITS, **controller_start}
    return crane_start, start


@pytest.fixture(scope="session")
def runs(fmus):
    """Every move and mode through the fmpy master (Jacobi order)."""
    return {(move, mode): closed_loop.run_fmpy(*fmus, *_starts(move, mode), DURATION, STEP)
            for move in MOVES for mode in MODES}


def measure(r, move):
    """(arrival, residual swing, final error) by the scenarios' own measure."""
    _, _, _, target, _ = MOVES[move]
    m = closed_loop_scenarios.measure(r, move, target)
    assert not np.isnan(m["arrival"]), "never arrived, or no 20 s after arrival"
    return m["arrival"], m["residual"], m["final_error"]


@pytest.mark.parametrize("move", MOVES)
@pytest.mark.parametrize("mode", MODES)
def test_limits_are_never_exceeded_and_the_move_ends_on_target(runs, move, mode):
    r = runs[move, mode]
    for name, a, v in (("girder", "limit.aGirder", "limit.vGirder"), ("trolley1", "limit.aTrolley", "limit.vTrolley"),
                       ("trolley2", "limit.aTrolley", "limit.vTrolley")):
        assert np.max(np.abs(r[f"controller.{name}.a"])) <= LIMITS[a]
        assert np.max(np.abs(r[f"{name}.speed"])) <= LIMITS[v] * (1 + 1e-12)
    assert np.array_equal(r["controller.trolley1.a"], r["controller.trolley2.a"])
    assert measure(r, move)[2] < 0.01


# measured here: residual swing trapezoid 0.0198 (girder) / 0.0214 rad (trolley); zvd
# 0.00125 / 0.00120 (15.9 / 17.8x smaller), lqr 0.00123 / 0.00119 (16.1 / 18.1x): the cargo's
# lean when the drive enters the band, which the shaped move's final phase sets (0.00116 rad
# on the rigid design model, approach.band = 1 cm). Arrival: trapezoid 16.57 s, zvd and lqr
# 20.27 s (1.22x).
@pytest.mark.parametrize("move", MOVES)
@pytest.mark.parametrize("mode", ["zvd", "lqr"])
def test_residual_swing_at_least_ten_times_smaller_than_the_trapezoids(runs, move, mode):
    _, plain, _ = measure(runs[move, "trapezoid"], move)
    _, swing, _ = measure(runs[move, mode], move)
    assert plain > 0.01
    assert swing * 10 <= plain, f"{swing:.4g} vs {plain:.4g} rad"


@pytest.mark.parametrize("move", MOVES)
@pytest.mark.parametrize("mode", ["zvd", "lqr"])
def test_arrival_no_later_than_1_3_times_the_trapezoids(runs, move, mode):
    plain, _, _ = measure(runs[move, "trapezoid"], move)
    t, _, _ = measure(runs[move, mode], move)
    assert t <= 1.3 * plain, f"{t:.3f} s vs {plain:.3f} s"


def test_controller_fmu_is_valid(fmus):
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(fmus[1])) == []


def test_libcosim_equals_the_fmpy_master(fmus, runs, tmp_path):
    """The same FMI calls in the same order (Jacobi: step both, then exchange), so equal
    (test_controller_fmu.py: the commands bit for bit); here every signal bit for bit,
    though libcosim's times (differences of nanosecond counts) and fmpy's (k h) differ in
    the last bits: the crane rounds them to whole nanoseconds (docs/model.md, "Integrator")."""
    crane_start, start = _starts("trolley", "lqr")
    osp = closed_loop.write_osp(tmp_path / "OspSystemStructure.xml", *fmus, crane_start, start, STEP, DURATION)
    r = closed_loop.run_libcosim(osp, DURATION, STEP)
    ref = runs["trolley", "lqr"]
    assert np.allclose(r["time"], ref["time"], rtol=0, atol=1e-9)
    for name in ref.dtype.names[1:]:
        np.testing.assert_array_equal(r[name], ref[name], err_msg=name)


def test_shipped_system_structure_is_generated(tmp_path):
    shipped = ROOT / closed_loop.SYSTEM     # relative to the clone's root
    expected = closed_loop.write_osp(tmp_path / "x.xml", *closed_loop.SHIPPED_ARGS)
    assert shipped.read_bytes() == expected.read_bytes()


BAD = [({"limit.aGirder": -0.1}, "limit.aGirder"), ({"design.rope1.l": 0.0}, "design.rope1.l"),
       ({"mode": 7}, "mode"), ({"approach.band": -0.01}, "approach.band")]


@pytest.mark.parametrize("bad,name", BAD)
def test_bad_parameter_fails_at_initialization_in_fmpy(fmus, bad, name):
    """In a child process: the pythonfmu controller's failure may crash the process after
    (pythonfmu 0.7.0's binary; tests/fmu/test_fmu_cosimulation.py), fmpy's default logger
    prints the FMU's messages to stdout."""
    code = ("import os, sys\n"
            "from fmpy.fmi1 import FMICallException\n"
            "from crane_scenarios.closed_loop import master as closed_loop\n"
            f"try:\n    closed_loop.run_fmpy({str(fmus[0])!r}, {str(fmus[1])!r}, {{}}, "
            f"{ {**LIMITS, **bad}!r}, 1.0, {STEP})\n"
            "except FMICallException as e:\n    print('RAISED', e, flush=True)\n"
            "sys.stdout.flush(); os._exit(0)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=str(ROOT), timeout=120)
    assert "RAISED fmi2ExitInitializationMode" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert f"invalid controller parameter {name}" in proc.stdout + proc.stderr


@pytest.mark.parametrize("bad,name", BAD)
def test_bad_parameter_fails_at_initialization_in_libcosim(fmus, bad, name, tmp_path):
    """In a child process: libcosim logs to the process's stdout/stderr."""
    osp = closed_loop.write_osp(tmp_path / "bad.xml", *fmus, {}, {**LIMITS, **bad}, STEP, 1.0)
    code = (f"from crane_scenarios.closed_loop import master as closed_loop\n"
            f"closed_loop.run_libcosim({str(osp)!r}, 1.0, {STEP})\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=str(ROOT), timeout=120)
    assert proc.returncode != 0
    assert f"invalid controller parameter {name}" in proc.stdout + proc.stderr


# --------------------------------------------------------------------------- scenario files

def test_shipped_closed_loop_scenarios_load():
    shipped = closed_loop_scenarios.shipped()
    assert [p.stem for p in shipped] == ["girder_travel", "trolley_traverse"]
    for path in shipped:
        sc = closed_loop_scenarios.load(path)
        assert [v.id for v in sc.variants] == ["baseline", "soft_rope", "soft_girder"]
        assert len(list(sc.runs())) == 12 and sc.distance == 6.0


@pytest.mark.parametrize("text,message", [
    ('[scenario]\nmove = "sideways"\ndistance = 1.0\nduration = 30.0\nstep = 0.01\n', "move: must be one of"),
    ('[scenario]\nmove = "girder"\ndistance = 1.0\nduration = -1\nstep = 0.01\n[[variant]]\nlabel = "a"\n', "duration"),
    ('[scenario]\nmove = "girder"\ndistance = 1.0\nduration = 30.0\nstep = 0.01\n[controller]\n"limit.aCargo" = 1\n[[variant]]\nlabel = "a"\n', '"limit.aCargo": unknown controller variable'),
    ('[scenario]\nmove = "girder"\ndistance = 1.0\nduration = 30.0\nstep = 0.01\n[[variant]]\nlabel = "a"\ncrane = { "rope1.EA" = -1.0 }\n', "rope1.EA"),
    ('[scenario]\nmove = "girder"\ndistance = 1.0\nduration = 30.0\nstep = 0.01\n', "no [[variant]]"),
])
def test_bad_closed_loop_scenario_is_named(tmp_path, text, message):
    from crane_scenarios.common.scenario import ScenarioError
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match="bad.toml") as e:
        closed_loop_scenarios.load(path)
    assert message in str(e.value)


def test_closed_loop_command_writes_runs_figures_and_report(fmus, tmp_path):
    """A short move through the CLI's runner: CSVs, the three figures, the report's table and
    finding, with the elastic design; the numbers in the report are measure()'s."""
    from fmpy.util import read_csv
    path = tmp_path / "short.toml"
    path.write_text('''[scenario]
title = "short"
move = "trolley"
distance = 1.0
duration = 40.0
step = 0.01
elastic_design = true
[crane]
"trolley1.x0" = 1.0
"trolley2.x0" = 3.5
[[variant]]
id = "baseline"
label = "baseline"
[[variant]]
id = "soft"
label = "soft girder"
crane = { "girder.EIw" = 1.5e3, "girder.EIv" = 1.5e3 }
''')
    out = closed_loop_scenarios.run([path], out=tmp_path / "out", fmus=fmus, workers=2,
                                    progress=lambda m: None)
    folder = out / "short"
    assert sorted(p.name for p in folder.glob("*.png")) == ["short_position.png", "short_residual.png", "short_swing.png"]
    assert len(list(folder.glob("*.csv"))) == 8
    r = read_csv(str(folder / "soft_lqr.csv"))
    m = closed_loop_scenarios.measure(r, "trolley", 2.0)
    report = (out / "closed_loop.md").read_text()
    assert f"{m['residual']:.3g}" in report and "**soft girder**" in report
    assert np.max(np.abs(r["controller.trolley1.a"])) <= 0.1
    with pytest.raises(Exception, match="holds no closed_loop.md .* refusing to replace it"):
        closed_loop_scenarios.run([path], out=tmp_path, fmus=fmus)


# --------------------------------------------------------------------------- linear closed loop

@pytest.mark.parametrize("variant", ["rigid", "baseline", "soft rope", "soft girder"])
def test_rigid_lqr_keeps_the_elastic_crane_stable(variant):
    """The rigid design in the loop with each elastic crane's full linear axis model (every
    mode the axis's input reaches, Jacobi delay): the swing modes are damped (zeta > 0.1,
    measured 0.15);
    no mode grows faster than 1e-4 1/s (the undamped crane's modes the measurements do not
    see stay undamped; the highest girder mode, 84 rad/s on the baseline, grows at
    1.8e-5 1/s, which 1 % structural damping removes). Without the Kalman filter (the state
    reconstructed from the measurements by least squares) the girder's horizontal mode is
    destabilized, growing at more than 0.05 1/s: the reason for the filter."""
    import dataclasses
    from crane import Parameters
    from crane import control
    plant_params = {"rigid": Parameters(n_girder=0, n_rope=0), "baseline": Parameters(),
                    "soft rope": Parameters(EA1=2.8e2, EA2=2.8e2),
                    "soft girder": Parameters(EI_w=1.5e3, EI_v=1.5e3)}[variant]
    rigid = Parameters(n_girder=0, n_rope=0)
    for axis, model, plant in zip(control.AXES, control.axis_models(rigid),
                                  control.axis_models(plant_params, reduce=False)):
        design = control.lqr_design(model, STEP, control.Tuning())
        s = control.closed_loop_eigenvalues(design, plant, STEP)
        swing = s[(np.abs(s.imag) > 1.0) & (np.abs(s.imag) < 3.0)]
        assert len(swing) >= 2 and np.min(-swing.real / np.abs(swing)) > 0.1, (axis.name, swing)
        assert np.max(s.real) < 1e-4, (axis.name, s[np.argmax(s.real)])
        if variant == "rigid":      # on its own design model: every mode decays
            assert np.max(s.real) < -0.1
        if axis.name == "girder" and variant != "rigid":   # direct reconstruction, no filter
            direct = dataclasses.replace(design, L=np.linalg.pinv(design.C))
            unfiltered = control.closed_loop_eigenvalues(direct, plant, STEP)
            assert np.max(unfiltered.real) > 0.05


# --------------------------------------------------------------------------- design pieces

@pytest.mark.parametrize("distance", [6.0, -3.0, 1.0, 0.05, 1e-4])
@pytest.mark.parametrize("final", [None, (0.03, 1.87)])
def test_move_is_exact_and_within_the_limits(distance, final):
    """The plain trapezoid and a move with a gentle final phase (0.03 m/s2 over 1.87 s)."""
    from crane.control import move_steps
    h, a_max, v_max = 0.01, 0.1, 0.5
    a = move_steps(distance, a_max, v_max, h, *(final or ()))
    v = h * np.cumsum(a)
    x = np.sum(h * np.concatenate([[0.0], v[:-1]]) + 0.5 * h * h * a)   # zero-order hold
    assert abs(x - distance) < 1e-12 * max(1.0, abs(distance))
    assert abs(v[-1]) < 1e-12
    assert np.max(np.abs(a)) <= a_max and np.max(np.abs(v)) <= v_max * (1 + 1e-12)
    if final and abs(distance) >= 1.0:      # long enough for the whole final phase
        tail = a[-int(round(final[1] / h)) + 1:]
        assert np.allclose(np.abs(tail[:-1]), final[0], rtol=1e-9) and np.max(np.abs(tail)) <= final[0] * (1 + 1e-9)


@pytest.mark.parametrize("positions", [(4.0, 6.5), (1.0, 3.5)])
def test_swing_mode_of_an_elastic_design_is_the_cargos_swing(positions):
    """The mode the shaper and the final phase are designed for (axis_model's swing_omega)
    on the elastic baseline (N = 3, M = 1), both axes: the cargo's swing, within 1 % of the
    rigid crane's (measured 0-0.7 %), not a girder mode (8.35 rad/s in the traverse, which
    the eigenvectors of the full axis model, drive included, once picked)."""
    from crane import Parameters
    from crane.control import AXES, axis_model
    rigid = Parameters(n_girder=0, n_rope=0)
    elastic = Parameters(X1_0=positions[0], X2_0=positions[1])
    for axis in AXES:
        expected = axis_model(rigid, axis).swing_omega
        assert abs(axis_model(elastic, axis).swing_omega / expected - 1) < 0.01, axis.name


def test_zvd_leaves_no_swing_on_the_rigid_crane_and_the_plain_move_does():
    """The controller (crane.control, no FMU) on the rigid crane (CraneModel), both axes, in
    the Jacobi timing: after the shaped command ZVD and LQR leave < 1e-5 rad (rounding the
    shaper's delays to 10 ms steps and the nonlinearity), the plain trapezoid 0.02 rad; the
    open-loop moves end on target to 1e-9 m, the LQR's feedback to 1e-8 m after 30 s. From
    the drive entering the band (approach.band, 1 cm) on, the shaped moves' cargo leans at
    most (x/g)(1 - cos omega t_f), the lean of the final phase (crane.control.shaped_move:
    braking at x = 2 band / t_f^2 over the shaper's last delay step t_f = T/2): measured
    equal to 2e-5 relative."""
    from crane import CraneModel, Parameters
    from crane.control import AXES, Controller, Tuning, axis_model, zvd_shaper
    rigid = Parameters(n_girder=0, n_rope=0)
    late = {}
    for mode in ("zvd", "lqr", "trapezoid"):
        c = Controller({**LIMITS, "mode": MODES[mode], "design.girder.modes": 0, "design.rope.modes": 0})
        m = CraneModel(rigid)
        u, out, rows = (0.0, 0.0, 0.0), m.output_dict(), []
        for k in range(3000):
            new = c.step(out, {"target.y": 6.0, "target.x": 4.0 + 3.0})
            m.advance((k + 1) * STEP, u)
            u, out = (new["girder.a"], new["trolley1.a"], new["trolley2.a"]), m.output_dict()
            rows.append([out[n] for n in ("girder.y", "trolley1.x", "rope1.thetaY", "rope2.thetaY",
                                          "rope1.thetaX", "rope2.thetaX")])
        r = np.array(rows)
        late[mode] = np.max(np.abs(r[2500:, 2:]))       # 25-30 s: both commands are over
        exact = 1e-6 if mode == "lqr" else 1e-9     # the feedback converges (1e-8 m at 30 s)
        assert abs(out["girder.y"] - 6.0) < exact and abs(out["trolley1.x"] - 7.0) < exact
        if mode == "trapezoid":
            continue
        omega = axis_model(rigid, AXES[0]).swing_omega
        amp, delay = zvd_shaper(omega, 0.0, STEP)
        t_f = (delay[-1] - delay[-2]) * STEP
        lean = 2 * Tuning.band / t_f ** 2 / rigid.g * (1 - np.cos(omega * t_f))
        for position, target, angles in ((0, 6.0, slice(2, 4)), (1, 7.0, slice(4, 6))):
            inside = np.nonzero(np.abs(r[:, position] - target) > Tuning.band)[0][-1] + 1
            swing = np.max(np.abs(r[inside:, angles]))
            assert abs(swing / lean - 1) < 1e-3, (mode, swing, lean)
    assert late["zvd"] < 1e-5 and late["lqr"] < 1e-5 and late["trapezoid"] > 0.015, late
