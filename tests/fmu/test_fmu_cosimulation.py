"""The pythonfmu FMU ElasticDualTrolleyCrane: built by build_fmu.py, driven by fmpy and libcosim.

The FMU is built once per session by ``python build_fmu.py`` (what users run) into a temporary
folder. Its results are compared with the direct solve of the model core; failures must
reach the importer as a failed call (pythonfmu's fmi2Fatal) with a message logged at status
error, and leave the process able to run other and new instances.

These tests never pass ``logger=`` to fmpy: an autouse fixture points fmpy's process-wide
logger proxy at one logger that lives as long as the process (tests/support/fmi.py says why).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import apply_start_values, instantiate_fmu
from fmpy.validation import validate_fmu

from crane import native_build
from crane_build import is_stale, sources
from support import ROOT
import crane
from crane import PARAMETERS, CraneModel, Parameters
from support.fmi import LOG, accel_of, input_signal, logged, route_fmi2_log, run_libcosim

FMI2_ERROR = 3
# pythonfmu's binary reports an exception of the slave as fmi2Fatal; the slave has logged
# the message at status error before (README, "Which FMU where")
PYTHONFMU_FAILURE = 4
OUTPUT_NAMES = crane.OUTPUT_NAMES
INPUT_NAMES = tuple(i.name for i in crane.INPUTS)
UNITS = {o.name: o.unit for o in crane.OUTPUTS}
DT = 0.01


@pytest.fixture(autouse=True)
def fmpy_log():
    """fmpy's log (tests/support/fmi.py), cleared for each test."""
    return route_fmi2_log()


# --------------------------------------------------------------------------- the FMU

# The FMU is conftest's crane_fmu (built once per session); these are short names for it.

@pytest.fixture(scope="session")
def fmu(crane_fmu) -> Path:
    return crane_fmu


@pytest.fixture(scope="session")
def md(crane_md):
    return crane_md


@pytest.fixture(scope="session")
def unzipped(crane_unzipped) -> str:
    return str(crane_unzipped)


@pytest.fixture(scope="session")
def vr(md) -> dict:
    return {v.name: v.valueReference for v in md.modelVariables}


IN_VR = [i.vr for i in crane.INPUTS]    # the tables' value references (the FMU's: see
OUT_VR = [o.vr for o in crane.OUTPUTS]  # test_fmu_is_valid_and_self_describing)


def instance(md, unzipped, start_values=None, t0=0.0, initialize=True) -> FMU2Slave:
    """fmpy's instance of the FMU, logging on; unless initialize is false, set up at t0 and
    initialized with start_values (FMU names)."""
    slave = instantiate_fmu(unzipped, md, debug_logging=True)
    if initialize:
        slave.setupExperiment(startTime=t0)
        slave.enterInitializationMode()
        set_values(slave, md, start_values or {})
        slave.exitInitializationMode()
    return slave


def set_values(slave, md, values: dict) -> None:
    """fmpy's apply_start_values, which must know every name."""
    assert apply_start_values(slave, md, values) == {}


def outputs(slave) -> np.ndarray:
    return np.array(slave.getReal(OUT_VR))


def step(slave, t, h, accel=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Hold the accelerations over [t, t + h]; the outputs at t + h."""
    slave.setReal(IN_VR, list(accel))
    slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    return outputs(slave)


def free(slave) -> None:
    slave.terminate()
    slave.freeInstance()


# --------------------------------------------------------------------------- scenarios

# Piecewise-constant accelerations (girder, trolley 1, trolley 2) in m/s2 from a start time
# in ms on; all corners on the 1-ms and 10-ms grids. Girder travel and both trolleys moving.
MIXED = ((0, (0.02, 0.0, 0.0)), (2000, (0.02, 0.01, 0.0)), (3000, (0.02, 0.01, 0.01)),
         (5000, (-0.02, 0.01, 0.01)), (6000, (-0.02, -0.01, 0.01)), (7000, (-0.02, -0.01, -0.01)),
         (10000, (0.0, 0.0, -0.01)), (11000, (0.0, 0.0, 0.0)))
MIXED_PARAMETERS = {"init.thetaY1": 0.03, "init.thetaY2": 0.03, "girder.zeta": 0.01}
A_BASE = 0.133 / 15.0
BASELINE = ((0, (A_BASE, 0.0, 0.0)), (15000, (0.0, 0.0, 0.0)), (45000, (-A_BASE, 0.0, 0.0)))


def mixed_step(slave, k) -> np.ndarray:
    """Communication step k (10 ms) of the MIXED drive."""
    return step(slave, k * DT, DT, accel_of(MIXED)(k * DT))


def parameters(fmi_values=None) -> Parameters:
    return Parameters.from_fmi(dict(fmi_values or {}))


def assert_close(result, reference, what):
    """1e-6 in m and rad; outputs in other units to 1e-6 of their largest magnitude."""
    for name in OUTPUT_NAMES:
        a, b = np.asarray(result[name]), np.asarray(reference[name])
        scale = 1.0 if UNITS[name] in ("m", "rad") else max(1.0, float(np.max(np.abs(b))))
        err = float(np.max(np.abs(a - b)))
        assert err <= 1e-6 * scale, f"{what}: {name} differs by {err:.3g} {UNITS[name]}"


# --------------------------------------------------------------------------- build, XML

def test_fmu_is_valid_and_self_describing(fmu, md):
    assert validate_fmu(str(fmu)) == []
    root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    assert root.get("modelName") == "ElasticDualTrolleyCrane"
    for attr in ("description", "author", "version", "license"):
        assert root.get(attr), attr
    cs = md.coSimulation
    assert cs.modelIdentifier == "ElasticDualTrolleyCrane"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 60.0, 0.01)

    variables = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == list(INPUT_NAMES)
    assert [v.name for v in md.modelVariables if v.causality == "output"] == list(OUTPUT_NAMES)
    assert [v.name for v in md.modelVariables if v.causality == "parameter"] == [s.name for s in PARAMETERS]
    units = {u.name: u for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real" and v.unit:
            assert v.unit in units, f"{v.name}: unit {v.unit} not defined"
    for s in PARAMETERS:
        v = variables[s.name]
        assert (v.type, v.variability, v.initial) == (s.kind, "fixed", "exact")
        start = {"Real": float, "Integer": int, "Boolean": lambda x: x in (True, "true")}[s.kind](v.start)
        assert start == s.start, s.name
        assert (v.unit or "") == (s.unit if s.kind == "Real" else "")
    for o in (*crane.INPUTS, *crane.OUTPUTS):
        assert (variables[o.name].unit or "") == o.unit
    angles = [v for v in md.modelVariables if v.unit == "rad"]
    assert angles and all(v.displayUnit == "deg" for v in angles)
    deg = [d for d in units["rad"].displayUnits if d.name == "deg"][0]
    assert deg.factor == pytest.approx(180 / math.pi)
    assert units["N.m2"].baseUnit.kg == 1 and units["N.m2"].baseUnit.m == 3 and units["N.m2"].baseUnit.s == -2
    assert units["m/s2"].baseUnit.m == 1 and units["m/s2"].baseUnit.s == -2
    assert [u.variable.name for u in md.initialUnknowns] == list(OUTPUT_NAMES)
    tables = {s.name: s.vr for s in PARAMETERS} | {o.name: o.vr for o in (*crane.INPUTS, *crane.OUTPUTS)}
    assert {v.name: v.valueReference for v in md.modelVariables} == tables


def test_fmu_bundles_the_model_package(fmu):
    names = set(zipfile.ZipFile(fmu).namelist())
    expected = {f"resources/crane/{p.relative_to(sources.CRANE_DIR).as_posix()}"
                for p in sources.package_files(sources.CRANE_DIR)}
    expected |= {f"resources/crane/core/{p.name}" for p in sources.package_files(sources.CORE_DIR)}
    assert expected <= names
    kernels = [n for n in names if n.startswith("resources/crane/core/" + native_build.LIBRARY_PREFIX)]
    assert kernels == [f"resources/crane/core/{native_build.library_name()}"]  # never stale ones
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)
    assert "resources/ElasticDualTrolleyCrane.py" in names
    assert not is_stale(fmu)


def test_is_stale(fmu, tmp_path):
    assert is_stale(tmp_path / "missing.fmu")
    old = tmp_path / "old.fmu"
    shutil.copy(fmu, old)
    os.utime(old, (1e9, 1e9))  # 2001: older than every source file
    assert is_stale(old)


def test_build_script_help():
    out = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "--out" in out


def test_fmu_needs_nothing_outside_itself(fmu, tmp_path):
    """A fresh interpreter without the source tree on its path, without a C compiler and
    without scipy runs the FMU (its own crane package and compiled kernel; numpy only)."""
    script = textwrap.dedent(f"""
        import importlib.util, json, sys
        # hide the source tree: its folders on sys.path, an editable install's import hook
        sys.path[:] = [p for p in sys.path if p not in ("", ".", {str(ROOT)!r}, {str(ROOT / "src")!r})]
        sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in str(getattr(f, "__module__", "")).lower()]
        assert importlib.util.find_spec("crane") is None, "crane must not be importable here"
        sys.modules["scipy"] = None   # any import of scipy now fails
        import fmpy
        r = fmpy.simulate_fmu({str(fmu)!r}, stop_time=1.0, output_interval=0.01,
                              start_values={{"girder.modes": 2}})
        print(json.dumps([float(r["cargo.z"][-1]), sys.modules["_ElasticDualTrolleyCrane_crane"].__file__]))
    """)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "CC")}
    env.update(CC="/nonexistent/cc", XDG_CACHE_HOME=str(tmp_path / "cache"))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    z, origin = json.loads(done.stdout.strip().splitlines()[-1])
    assert 3.0 < z < 4.0
    assert str(ROOT) not in origin


# --------------------------------------------------------------------------- fmpy

def test_simulate_fmu_with_input_equals_direct_solve(fmu, md):
    """fmpy's simulate_fmu with an input signal and parameters: the direct solve's results."""
    t_end = 15.0
    ref = crane.simulate(parameters(MIXED_PARAMETERS), t_end, DT, accel_of(MIXED))
    res = simulate_fmu(str(fmu), stop_time=t_end, output_interval=DT, input=input_signal(MIXED, t_end),
                       start_values=MIXED_PARAMETERS, model_description=md)
    assert len(res) == len(ref)
    np.testing.assert_allclose(res["time"], ref["time"], atol=1e-9)
    assert_close(res, ref, "simulate_fmu vs direct solve")
    assert np.ptp(res["trolley1.x"]) > 0.1 and np.ptp(res["girder.y"]) > 0.4  # the drives moved


def test_results_do_not_depend_on_the_communication_step(fmu, md):
    t_end = 15.0
    signal = input_signal(MIXED, t_end)
    coarse = simulate_fmu(str(fmu), stop_time=t_end, output_interval=0.01, input=signal,
                          start_values=MIXED_PARAMETERS, model_description=md)
    fine = simulate_fmu(str(fmu), stop_time=t_end, output_interval=0.001, input=signal,
                        start_values=MIXED_PARAMETERS, model_description=md)
    fine = fine[::10]
    np.testing.assert_allclose(fine["time"], coarse["time"], atol=1e-9)
    assert_close(fine, coarse, "1 ms vs 10 ms")


def test_step_loop_equals_direct_solve_with_variable_steps_and_start_time(md, unzipped):
    """FMU2Slave: outputs right after initialization, a variable communication step and a
    start time other than 0 give exactly what the model core gives for the same calls."""
    t0 = 2.5
    p = parameters({"rope.modes": 2, "girder.modes": 2, "init.thetaX1": 0.05})
    inst = instance(md, unzipped, start_values={"rope.modes": 2, "girder.modes": 2, "init.thetaX1": 0.05}, t0=t0)
    model = CraneModel(p, t0=t0)
    np.testing.assert_array_equal(outputs(inst), model.outputs())
    # the FMU's resources (its crane, its pythonfmu) do not stay on the host's sys.path
    assert os.path.join(str(unzipped), "resources") not in [os.path.abspath(p) for p in sys.path if p]
    accel = accel_of(MIXED)
    steps = [0.01, 0.005, 0.02, 0.001, 0.05, 0.01] * 40
    t = t0
    for h in steps:
        a = accel(t - t0)
        out = step(inst, t, h, a)
        t += h
        model.advance(model.t + h, a)
        np.testing.assert_allclose(out, model.outputs(), rtol=0, atol=1e-12)
    assert model.t == pytest.approx(t0 + sum(steps))
    free(inst)


def test_initial_unknowns_readable_in_initialization_mode(md, unzipped):
    inst = instance(md, unzipped, initialize=False)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    set_values(inst, md, {"cargo.m": 2.0})
    during = outputs(inst)
    inst.exitInitializationMode()
    expected = CraneModel(parameters({"cargo.m": 2.0})).outputs()
    np.testing.assert_array_equal(during, expected)
    np.testing.assert_array_equal(outputs(inst), expected)
    free(inst)


def test_reset_starts_over_with_new_parameters(md, unzipped):
    inst = instance(md, unzipped)
    for k in range(50):
        step(inst, k * 0.01, 0.01, (0.05, 0.0, 0.0))
    inst.reset()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    set_values(inst, md, {"rope.modes": 0, "girder.modes": 0})
    inst.exitInitializationMode()
    model = CraneModel(parameters({"rope.modes": 0, "girder.modes": 0}))
    np.testing.assert_array_equal(outputs(inst), model.outputs())
    model.advance(0.01, (0.05, 0.0, 0.0))
    np.testing.assert_array_equal(step(inst, 0.0, 0.01, (0.05, 0.0, 0.0)), model.outputs())
    free(inst)


# --------------------------------------------------------------------------- libcosim

def test_libcosim_baseline_equals_direct_solve(fmu, vr):
    """libcosim (a C++ importer) runs the 60-s baseline with the direct solve's results."""
    data = run_libcosim(fmu, BASELINE, vr["girder.a"], [vr[n] for n in OUTPUT_NAMES], 60.0)
    ref = crane.simulate(Parameters(), 60.0, DT, accel_of(BASELINE))[1:]
    assert data["steps"] == list(range(1, len(ref) + 1))
    times = np.array(data["times"]) * 1e-9
    assert len(times) == len(ref)
    np.testing.assert_allclose(times, ref["time"], atol=1e-9)
    result = {n: np.array(v) for n, v in zip(OUTPUT_NAMES, data["values"])}
    assert_close(result, ref, "libcosim vs direct solve")
    assert result["girder.y"][-1] == pytest.approx(0.133 * 45.0, rel=1e-9)  # 0.5*15*v + 30*v + 0.5*15*v


# --------------------------------------------------------------------------- state

def test_get_set_state_repeats_bit_for_bit(md, unzipped):
    inst = instance(md, unzipped, start_values=MIXED_PARAMETERS)
    for k in range(150):
        mixed_step(inst, k)
    state, saved = inst.getFMUstate(), outputs(inst)
    first = [mixed_step(inst, k) for k in range(150, 250)]
    step(inst, 2.5, 0.3, (1.0, -0.2, 0.3))  # wander off
    inst.setFMUstate(state)
    np.testing.assert_array_equal(outputs(inst), saved)
    again = [mixed_step(inst, k) for k in range(150, 250)]
    np.testing.assert_array_equal(np.array(again), np.array(first))
    inst.freeFMUstate(state)
    free(inst)


def test_serialized_state_continues_bit_for_bit_in_another_instance(md, unzipped, vr):
    """Serialize in one instance; deserialize into the same instance and into a new instance
    initialized with other parameters: both continue exactly like the original."""
    a = instance(md, unzipped, start_values=MIXED_PARAMETERS)
    for k in range(120):
        mixed_step(a, k)
    state = a.getFMUstate()
    blob = a.serializeFMUstate(state)
    a.freeFMUstate(state)
    first = [mixed_step(a, k) for k in range(120, 200)]

    restored = a.deSerializeFMUstate(blob)
    a.setFMUstate(restored)
    a.freeFMUstate(restored)
    np.testing.assert_array_equal(np.array([mixed_step(a, k) for k in range(120, 200)]), np.array(first))

    b = instance(md, unzipped, start_values={"rope1.EA": 1.0e4, "girder.modes": 1})
    restored = b.deSerializeFMUstate(bytes(blob))
    b.setFMUstate(restored)
    b.freeFMUstate(restored)
    np.testing.assert_array_equal(np.array([mixed_step(b, k) for k in range(120, 200)]), np.array(first))
    assert b.getReal([vr["rope1.EA"]]) == [MIXED_PARAMETERS.get("rope1.EA", 2.8e3)]
    free(a)
    free(b)


def test_interleaved_instances_are_independent(md, unzipped):
    """Two instances with different parameters and inputs, stepped alternately, each equal
    to its own model core run."""
    pa, pb = {"rope1.EA": 2.8e4, "rope2.EA": 2.8e4}, {"cargo.m": 0.4, "girder.EIw": 1.5e3, "init.thetaX1": 0.05}
    a, b = instance(md, unzipped, pa), instance(md, unzipped, pb)
    ma, mb = CraneModel(parameters(pa)), CraneModel(parameters(pb))
    acc_a, acc_b = accel_of(MIXED), accel_of(BASELINE)
    for i in range(300):
        t = i * DT
        out_a = step(a, ma.t, DT, acc_a(t))  # the FMUs' times, as the models': sums of DT
        out_b = step(b, mb.t, DT, acc_b(t))
        ma.advance(ma.t + DT, acc_a(t))
        mb.advance(mb.t + DT, acc_b(t))
        np.testing.assert_array_equal(out_a, ma.outputs())
        np.testing.assert_array_equal(out_b, mb.outputs())
    free(a)
    free(b)


# --------------------------------------------------------------------------- errors
# pythonfmu 0.7.0's own binary reports an exception of the slave as fmi2Fatal, after the slave
# has logged its message at status error (fmpy shows it with logging on). The process that
# made the failed call may crash later: SIGSEGV after a few failed calls, or at exit once a
# failed instance is freed (reproduced with a ten-line pythonfmu slave; README, "Which FMU
# where"). So each failure here runs in a fresh process, which reports what the importer saw
# and then ends without Python's finalization. The standalone FMU's error paths (fmi2Error;
# the instance and the process go on) are tested in test_standalone_fmu.py and test_fmi3.py.

FAILURE = r"""
import json, math, os, sys
from fmpy import read_model_description, instantiate_fmu
from fmpy.fmi1 import FMICallException

unzipped, case = sys.argv[1], json.loads(sys.argv[2])
md = read_model_description(unzipped)
vr = {v.name: v.valueReference for v in md.modelVariables}
kind = {v.name: v.type for v in md.modelVariables}
log = []
slave = instantiate_fmu(unzipped, md, debug_logging=True,
                        logger=lambda env, name, status, category, message: log.append((status, message.decode())))
result = {"failed": None, "status": None}

def call(what, f, *args, **kwargs):
    try:
        return f(*args, **kwargs)
    except FMICallException as e:
        result.update(failed=what, status=e.status)
        raise

def set_values(values):
    for name, value in values.items():
        setter = {"Real": slave.setReal, "Integer": slave.setInteger, "Boolean": slave.setBoolean}[kind[name]]
        call("set " + name, setter, [vr[name]], [value])

try:
    if case.get("before_init"):
        call(case["before_init"][0], getattr(slave, case["before_init"][0]), *case["before_init"][1])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    set_values(case.get("set", {}))
    call("exitInitializationMode", slave.exitInitializationMode)
    for k, accel in enumerate(case.get("steps", [])):
        slave.setReal([vr["girder.a"], vr["trolley1.a"], vr["trolley2.a"]], accel)
        call("doStep", slave.doStep, currentCommunicationPoint=k * 0.01, communicationStepSize=0.01)
    if case.get("after"):
        call(case["after"][0], getattr(slave, case["after"][0]), *case["after"][1])
except FMICallException:
    pass
result["errors"] = [m for s, m in log if s == 3]
print(json.dumps(result), flush=True)
os._exit(0)   # before the crash pythonfmu's binary may leave for Python's finalization
"""

A = (0.01, 0.0, 0.0)
FAILURES = {
    "rope1.EA = -1": ({"set": {"rope1.EA": -1.0}}, "exitInitializationMode", ["rope1.EA", "-1.0", "[1, 1e+13] N"]),
    "girder.modes = 11": ({"set": {"girder.modes": 11}}, "exitInitializationMode", ["girder.modes", "11", "[0, 10]"]),
    "trolley2.x0 off the girder": ({"set": {"trolley2.x0": 12.0}}, "exitInitializationMode", ["trolley2.x0", "[0, girder.L = 10.5]"]),
    "init.thetaX1 = 2": ({"set": {"init.thetaX1": 2.0}}, "exitInitializationMode", ["init.thetaX1", "[-1.5, 1.5] rad"]),
    "g = nan": ({"set": {"g": math.nan}}, "exitInitializationMode", ["g", "nan", "finite"]),
    "girder.a = nan": ({"steps": [A] * 10 + [(math.nan, 0.0, 0.0)]}, "doStep", ["girder.a", "nan", "t = 0.1"]),
    "trolley1.a = inf": ({"steps": [A] * 10 + [(0.0, math.inf, 0.0)]}, "doStep", ["trolley1.a", "inf"]),
    "trolley2 off the girder": ({"steps": [A] * 10 + [(0.0, 0.0, 1.0e6)]}, "doStep", ["trolley2 leaves the girder", "speeds it up"]),
    "divergence": ({"steps": [A] * 10 + [(1.0e9, 0.0, 0.0)]}, "doStep", ["fmi2DoStep", "failed"]),
    "step budget": ({"set": {"rope1.l": 0.0297, "rope.zeta": 0.98, "rope.modes": 4, "solver.method": 1},
                     "steps": [A]}, "doStep", ["rope 1 axial mode 4", "solver.maxSteps"]),
    "fixed parameter set in step mode": ({"steps": [A], "after": ("setReal", [[0], [12.0]])}, "setReal", ["girder.L is fixed"]),
    "unknown value reference": ({"steps": [A], "after": ("getReal", [[10_000]])}, "getReal", ["value reference 10000"]),
    "output read before initialization": ({"before_init": ("getReal", [[30]])}, "getReal",
                                          ["girder.y has no value before fmi2EnterInitializationMode"]),
}


@pytest.mark.parametrize("case", FAILURES, ids=list(FAILURES))
def test_a_failure_is_fatal_with_the_message_logged(unzipped, case):
    spec, call, words = FAILURES[case]
    done = subprocess.run([sys.executable, "-c", FAILURE, str(unzipped), json.dumps(spec)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert r["failed"] == call and r["status"] == PYTHONFMU_FAILURE, r
    message = r["errors"][-1] if r["errors"] else ""
    for word in words:
        assert word in message, f"{word!r} not in the log: {r['errors']}"


REPEATED = r"""
from fmpy import read_model_description, instantiate_fmu
from fmpy.fmi1 import FMICallException
import sys
md = read_model_description(sys.argv[1])
by = {v.name: v.valueReference for v in md.modelVariables}
for _ in range(5):
    s = instantiate_fmu(sys.argv[1], md)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([by["rope1.EA"]], [-1.0])
    try:
        s.exitInitializationMode()
    except FMICallException:
        pass
    s.freeInstance()
print("done")
"""


@pytest.mark.xfail(strict=True, reason="pythonfmu 0.7.0's binary: SIGSEGV after failed calls")
def test_the_process_survives_five_failed_initializations(unzipped):
    """What fmpy's simulate_fmu does on a bad parameter, five times in one process, then a
    normal exit. The standalone FMU survives it (test_standalone_fmu.py); pythonfmu's binary
    does not (SIGSEGV): should a pythonfmu release fix it, this test says so. The crash does
    not come every time (3 runs in 4 here): the process is run up to five times, and only a
    release that survives all five passes."""
    for _ in range(5):
        done = subprocess.run([sys.executable, "-c", REPEATED, str(unzipped)], capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0 and "done" in done.stdout


def test_the_standalone_fmu_survives_five_failed_initializations(standalone_fmu, tmp_path):
    from fmpy import extract

    folder = extract(str(standalone_fmu), str(tmp_path / "standalone"))
    done = subprocess.run([sys.executable, "-c", REPEATED, folder], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and "done" in done.stdout, done.stderr[-2000:]
