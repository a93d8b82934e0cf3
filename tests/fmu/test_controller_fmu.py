"""The standalone controller FMU (standalone/AntiSwayController.fmu, FMI 2.0, and
AntiSwayController-fmi3.fmu): the C library behind the shared FMI layers, no Python at run
time. Its commands are the same bits in every importer: fmpy, libcosim, the C hosts
(tests/c_host) on Linux and, as the Windows DLL, under wine, and with another BLAS kernel
in the importing process. Its timing: a step of the sample time (to relative 1e-9) is a
sample, a shorter last step holds the commands, any other is refused; bad parameters are
refused at initialization, naming the parameter.

The reference run: the trolley traverse under LQR on the baseline crane (the standalone
crane FMU), 45 s at 10 ms, with the fmpy master of crane_scenarios.closed_loop.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description

from crane_scenarios.closed_loop import master as closed_loop
from support.fmi import route_fmi2_log
from support.standalone import compile_linux_host, compile_windows_host

STEP = 0.01
DURATION = 45.0
LIMITS = {"limit.aGirder": 0.1, "limit.vGirder": 0.5, "limit.aTrolley": 0.1, "limit.vTrolley": 0.5}
CRANE_START = {"trolley1.x0": 1.0, "trolley2.x0": 3.5}
START = {"mode": 1, "target.x": 7.0, "target.y": 6.0, **LIMITS, "design.trolley1.x0": 1.0,
         "design.trolley2.x0": 3.5}
LOG: list = []


@pytest.fixture(autouse=True)
def fmpy_log():
    return route_fmi2_log(LOG)


@pytest.fixture(scope="session")
def loop_fmus(standalone_fmu, controller_fmu):
    return standalone_fmu, controller_fmu


@pytest.fixture(scope="session")
def reference(loop_fmus):
    """The closed loop in fmpy, with the row of t = 0."""
    return closed_loop.run_fmpy(*loop_fmus, CRANE_START, START, DURATION, STEP, start_row=True)


def commands(r):
    return np.column_stack([r[f"controller.{n}"] for n in closed_loop.COMMANDS])


def test_controller_fmus_are_valid_with_the_tables_names_and_value_references(controller_fmu,
                                                                              controller_fmi3_fmu):
    from fmpy.validation import validate_fmu
    from crane.control import VARIABLES
    for path in (controller_fmu, controller_fmi3_fmu):
        assert validate_fmu(str(path)) == []
        md = read_model_description(str(path))
        found = {v.name: v.valueReference for v in md.modelVariables if v.name != "time"}
        assert found == {v.name: v.vr for v in VARIABLES}
        assert md.coSimulation.modelIdentifier == "AntiSwayController"
        with __import__("zipfile").ZipFile(path) as z:
            assert not [n for n in z.namelist() if n.endswith(".py")]   # no Python inside


def test_closed_loop_arrives_with_little_swing(reference):
    """The README's numbers of the LQR traverse (test_controller.py has the three modes)."""
    from crane_scenarios.closed_loop import scenarios as closed_loop_scenarios
    m = closed_loop_scenarios.measure(reference[1:], "trolley", 7.0)
    assert m["final_error"] < 0.01 and m["residual"] < 0.002 and m["arrival"] < 21.0, m


def test_fmu_equals_the_python_client_of_the_same_library(reference):
    """crane.control.Controller (the library compiled by the system's C compiler) on the
    crane outputs of the run: the same commands to 1e-12 m/s2 (two builds of one source)."""
    from crane.control import Controller
    c = Controller({k: v for k, v in START.items() if not k.startswith("target.")})
    targets = {"target.x": START["target.x"], "target.y": START["target.y"]}
    got = []
    for k in range(len(reference) - 1):
        measured = {n: reference[n][k] for n in closed_loop.MEASURED}
        got.append(list(c.step(measured, targets).values()))
    assert np.max(np.abs(np.array(got) - commands(reference)[1:])) < 1e-12


def _inputs_csv(reference, path: Path) -> Path:
    """The controller's inputs over step k: the crane's outputs at t_k, and the targets."""
    from crane.control import INPUT_NAMES
    columns = [reference[n][:-1] if n in closed_loop.MEASURED else np.full(len(reference) - 1, START[n])
               for n in INPUT_NAMES]
    rows = np.column_stack(columns)
    path.write_text("".join(",".join(repr(float(x)) for x in row) + "\n" for row in rows))
    return path


def _host_args(md, folder: str, csv: str, stop=DURATION, accumulate=False, **changes):
    from crane.control import INPUT_NAMES, OUTPUT_NAMES
    by_name = {v.name: v for v in md.modelVariables}
    token = md.guid if md.fmiVersion.startswith("2") else md.instantiationToken
    args = ["--dir", folder, "--id", md.coSimulation.modelIdentifier, "--token", token,
            "--outputs", ",".join(str(by_name[n].valueReference) for n in OUTPUT_NAMES),
            "--inputs-vr", ",".join(str(by_name[n].valueReference) for n in INPUT_NAMES),
            "--inputs", csv, "--stop", repr(stop), "--step", repr(STEP)]
    for name, value in {**{k: v for k, v in START.items() if not k.startswith("target.")}, **changes}.items():
        kind = "--int" if by_name[name].type in ("Integer", "Int32") else "--real"
        args += [kind, f"{by_name[name].valueReference}={float(value)!r}"]
    return args + (["--accumulate"] if accumulate else [])


def _host_rows(stdout: str) -> np.ndarray:
    return np.array([[float(x) for x in line.split(",")] for line in stdout.splitlines()
                     if line[:1].isdigit() or line[:1] == "-"])


@pytest.fixture(scope="session")
def hosts(tmp_path_factory):
    out = tmp_path_factory.mktemp("ctl_hosts")
    return {v: compile_linux_host(v, out / f"host{v}") for v in (2, 3)}


@pytest.fixture(scope="session")
def unzipped(controller_fmu, controller_fmi3_fmu, tmp_path_factory):
    out = tmp_path_factory.mktemp("ctl_unzipped")
    return {2: extract(str(controller_fmu), str(out / "fmi2")),
            3: extract(str(controller_fmi3_fmu), str(out / "fmi3"))}


@pytest.mark.parametrize("version", [2, 3])
def test_c_host_gives_the_same_bits(version, hosts, unzipped, reference, controller_fmu,
                                    controller_fmi3_fmu, tmp_path):
    """The C host (clean environment: no Python, no BLAS) fed the crane outputs of the fmpy
    run: every command bit for bit the fmpy run's, FMI 2.0 and FMI 3.0."""
    md = read_model_description(str(controller_fmu if version == 2 else controller_fmi3_fmu))
    csv = _inputs_csv(reference, tmp_path / "inputs.csv")
    proc = subprocess.run([str(hosts[version]), *_host_args(md, unzipped[version], str(csv))],
                          capture_output=True, text=True, env={}, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rows = _host_rows(proc.stdout)
    assert np.array_equal(rows[:, 1:], commands(reference))


@pytest.mark.wine
@pytest.mark.parametrize("version", [2, 3])
def test_windows_dll_under_wine_gives_the_same_bits(version, wine, unzipped, reference,
                                                    controller_fmu, controller_fmi3_fmu, tmp_path):
    md = read_model_description(str(controller_fmu if version == 2 else controller_fmi3_fmu))
    host = compile_windows_host(version, tmp_path / f"host{version}.exe")
    csv = _inputs_csv(reference, tmp_path / "inputs.csv")
    done = wine.run(host, _host_args(md, wine.path(Path(unzipped[version])), wine.path(csv)))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    rows = _host_rows(done.stdout)
    assert np.array_equal(rows[:, 1:], commands(reference))


@pytest.mark.parametrize("kernel", ["Prescott", "Haswell"])
def test_another_blas_kernel_gives_the_same_bits(kernel, loop_fmus, reference, tmp_path):
    """The same closed loop in a fresh process with OPENBLAS_CORETYPE set: the same bits."""
    out = tmp_path / "run.npy"
    code = (f"import numpy as np\nfrom crane_scenarios.closed_loop import master as closed_loop\n"
            f"r = closed_loop.run_fmpy({str(loop_fmus[0])!r}, {str(loop_fmus[1])!r}, {CRANE_START!r}, "
            f"{START!r}, {DURATION!r}, {STEP!r}, start_row=True)\n"
            f"np.save({str(out)!r}, np.column_stack([r['controller.' + n] for n in closed_loop.COMMANDS]))\n")
    env = {**os.environ, "OPENBLAS_CORETYPE": kernel}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert np.array_equal(np.load(out), commands(reference))


def test_libcosim_gives_the_same_bits(loop_fmus, reference, hosts, unzipped, controller_fmu, tmp_path):
    """The closed loop in libcosim (the FMUs in its worker threads) from an OSP file: the
    controller's commands there equal, bit for bit, the C host's fed the crane outputs that
    libcosim passed it (its observer's; the initial ones are the fmpy run's, the crane's
    initialization being the same). The loop itself follows the fmpy run to 1e-9 of each
    command's range, not bit for bit: libcosim's times (integer nanoseconds) differ from
    fmpy's k h in the last bits, and the crane integrates to them."""
    osp = closed_loop.write_osp(tmp_path / "OspSystemStructure.xml", *loop_fmus, CRANE_START, START,
                                STEP, DURATION)
    r = closed_loop.run_libcosim(osp, DURATION, STEP)
    seen = np.concatenate([reference[:1], np.asarray(r)[list(reference.dtype.names)]])  # (last unused)
    csv = _inputs_csv(np.rec.array(seen, dtype=reference.dtype), tmp_path / "inputs.csv")
    md = read_model_description(str(controller_fmu))
    proc = subprocess.run([str(hosts[2]), *_host_args(md, unzipped[2], str(csv))],
                          capture_output=True, text=True, env={}, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert np.array_equal(_host_rows(proc.stdout)[1:, 1:], commands(r))
    ranges = np.ptp(commands(reference), axis=0)
    assert np.all(np.max(np.abs(commands(r) - commands(reference)[1:]), axis=0) <= 1e-9 * ranges)


# --------------------------------------------------------------------------- timing

def test_accumulated_time_with_a_tiny_last_step_in_fmpy(loop_fmus, reference):
    """A master that sums t += 0.01 up to 45 s: its last step is 3.8e-13 s (the sum falls
    short), which the controller takes (holding its commands) and the crane too. The
    commands before equal the grid run's to 1e-9 m/s2 (measured 1.1e-12), not bit for bit:
    the crane integrates to the master's t + h, whose last bits differ from the grid's k h."""
    from fmpy import instantiate_fmu
    from fmpy.simulation import apply_start_values
    slaves = []
    for path, start in ((loop_fmus[0], CRANE_START), (loop_fmus[1], START)):
        md = read_model_description(str(path))
        s = instantiate_fmu(extract(str(path)), md, fmi_type="CoSimulation")
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        apply_start_values(s, md, dict(start))
        s.exitInitializationMode()
        slaves.append((s, {v.name: v.valueReference for v in md.modelVariables}))
    (crane, cvr), (ctl, kvr) = slaves
    measured = [cvr[n] for n in closed_loop.MEASURED]
    cmd_out = [kvr[n] for n in closed_loop.COMMANDS]
    cmd_in = [cvr[n] for n in closed_loop.COMMANDS]
    ctl_in = [kvr[n] for n in closed_loop.MEASURED]

    def exchange():
        y, u = crane.getReal(measured), ctl.getReal(cmd_out)
        crane.setReal(cmd_in, u)
        ctl.setReal(ctl_in, y)
        return u

    exchange()
    t, steps, got = 0.0, [], []
    while t < DURATION:
        h = min(STEP, DURATION - t)
        crane.doStep(t, h)
        ctl.doStep(t, h)
        got.append(exchange())
        steps.append(h)
        t += h
    assert 0 < steps[-1] < 1e-9 and len(steps) == 4501, steps[-3:]
    got = np.array(got)
    assert np.max(np.abs(got[:-1] - commands(reference)[1:])) < 1e-9
    assert np.array_equal(got[-1], got[-2])         # held over the short step
    for s, _ in slaves:
        s.terminate()
        s.freeInstance()


def _run_controller(controller_fmu, steps, start=None):
    """The controller alone in fmpy: doStep with these step sizes; the log."""
    from fmpy import instantiate_fmu
    from fmpy.simulation import apply_start_values
    md = read_model_description(str(controller_fmu))
    s = instantiate_fmu(extract(str(controller_fmu)), md, fmi_type="CoSimulation")
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        apply_start_values(s, md, {**START, **(start or {})})
        s.exitInitializationMode()
        t = 0.0
        for h in steps:
            s.doStep(t, h)
            t += h
        s.terminate()
    finally:
        s.freeInstance()


def test_a_step_of_twice_the_sample_is_refused(controller_fmu):
    from fmpy.fmi1 import FMICallException
    with pytest.raises(FMICallException, match="fmi2DoStep"):
        _run_controller(controller_fmu, [STEP, 2 * STEP])
    assert any("communication step 0.02 s differs from the sample time the controller is designed "
               "for, sampleTime = 0.01 s" in m for _, m in LOG), LOG


def test_steps_within_1e_9_of_the_sample_are_samples_and_none_follows_a_short_one(controller_fmu):
    from fmpy.fmi1 import FMICallException
    _run_controller(controller_fmu, [STEP * (1 + 5e-10), STEP * (1 - 5e-10), 0.004])
    with pytest.raises(FMICallException):
        _run_controller(controller_fmu, [STEP, 0.004, STEP])
    assert any("a step after one shorter than the sample time" in m for _, m in LOG), LOG


BAD = [({"limit.aGirder": -0.1}, "limit.aGirder"), ({"design.rope1.l": 0.0}, "design.rope1.l"),
       ({"mode": 7}, "mode"), ({"approach.band": -0.01}, "approach.band")]


@pytest.mark.parametrize("bad,name", BAD)
def test_bad_parameter_is_refused_at_initialization_in_fmpy(controller_fmu, bad, name):
    from fmpy.fmi1 import FMICallException
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        _run_controller(controller_fmu, [STEP], bad)
    assert any(f"invalid controller parameter {name} = " in m for _, m in LOG), LOG


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("bad,name", BAD)
def test_bad_parameter_is_refused_at_initialization_in_the_c_host(version, hosts, unzipped, bad,
                                                                  name, reference, controller_fmu,
                                                                  controller_fmi3_fmu, tmp_path):
    md = read_model_description(str(controller_fmu if version == 2 else controller_fmi3_fmu))
    csv = _inputs_csv(reference[:3], tmp_path / "inputs.csv")
    proc = subprocess.run([str(hosts[version]), *_host_args(md, unzipped[version], str(csv), stop=0.02, **bad)],
                          capture_output=True, text=True, env={}, timeout=60)
    assert proc.returncode == 3
    assert f"invalid controller parameter {name} = " in proc.stderr, proc.stderr


@pytest.mark.parametrize("version", [2, 3])
def test_c_host_with_accumulated_time_takes_the_tiny_last_step(version, hosts, unzipped, reference,
                                                               controller_fmu, controller_fmi3_fmu,
                                                               tmp_path):
    md = read_model_description(str(controller_fmu if version == 2 else controller_fmi3_fmu))
    csv = _inputs_csv(reference, tmp_path / "inputs.csv")
    proc = subprocess.run([str(hosts[version]), *_host_args(md, unzipped[version], str(csv), accumulate=True)],
                          capture_output=True, text=True, env={}, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = _host_rows(proc.stdout)
    assert len(rows) == 4502 and 0 < DURATION - rows[-2, 0] < 1e-9
    assert np.array_equal(rows[:-1, 1:], commands(reference))
    assert np.array_equal(rows[-1, 1:], rows[-2, 1:])
