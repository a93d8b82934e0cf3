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

def fmi_error(call, *args, **kwargs):
    with pytest.raises(FMICallException) as info:
        call(*args, **kwargs)
    assert info.value.status == PYTHONFMU_FAILURE, str(info.value)
    return info.value


def assert_process_still_runs_the_fmu(md, unzipped, other=None):
    """An instance created before the failure keeps working, and a new one runs."""
    if other is not None:
        before = outputs(other)
        after = step(other, 0.0, 0.01, (0.01, 0.0, 0.0))
        assert np.all(np.isfinite(after)) and not np.array_equal(before, after)
    fresh = instance(md, unzipped)
    out = [step(fresh, k * 0.01, 0.01, (A_BASE, 0.0, 0.0)) for k in range(20)]
    ref = crane.simulate(Parameters(), 0.2, 0.01, accel_of(BASELINE))
    np.testing.assert_allclose(out[-1], [ref[n][-1] for n in OUTPUT_NAMES], rtol=1e-9, atol=1e-12)
    free(fresh)


@pytest.mark.parametrize("name, value, words", [
    ("rope1.EA", -1.0, ["rope1.EA", "-1.0", "[1, 1e+13] N"]),
    ("girder.modes", 11, ["girder.modes", "11", "[0, 10]"]),
    ("trolley2.x0", 12.0, ["trolley2.x0", "12.0", "[0, girder.L = 10.5]"]),
    ("init.thetaX1", 2.0, ["init.thetaX1", "2.0", "[-1.5, 1.5] rad"]),
    ("g", math.nan, ["g", "nan", "finite"]),
])
def test_invalid_parameter_fails_initialization(md, unzipped, name, value, words):
    other = instance(md, unzipped)
    bad = instance(md, unzipped, initialize=False)
    bad.setupExperiment(startTime=0.0)
    bad.enterInitializationMode()
    set_values(bad, md, {name: value})
    fmi_error(bad.exitInitializationMode)
    message = logged(FMI2_ERROR)
    for word in words:
        assert word in message, f"{word!r} not in the log: {message}"
    bad.freeInstance()
    assert_process_still_runs_the_fmu(md, unzipped, other)
    free(other)


@pytest.mark.parametrize("accel, words", [
    ((math.nan, 0.0, 0.0), ["girder.a", "nan"]),
    ((0.0, math.inf, 0.0), ["trolley1.a", "inf"]),
    ((0.0, 0.0, -math.inf), ["trolley2.a", "inf"]),
    ((0.0, 0.0, 1.0e6), ["trolley2 leaves the girder", "trolley2.a = 1000000.0 speeds it up"]),   # drives trolley 2 off the girder
    ((1.0e9, 0.0, 0.0), ["fmi2DoStep", "failed"]),           # the solution diverges
])
def test_bad_input_or_divergence_fails_do_step(md, unzipped, accel, words):
    other = instance(md, unzipped)
    inst = instance(md, unzipped)
    for k in range(10):
        step(inst, k * 0.01, 0.01, (0.01, 0.0, 0.0))
    before = outputs(inst)
    with pytest.raises(FMICallException) as info:
        step(inst, 0.1, 0.01, accel)
    assert info.value.status == PYTHONFMU_FAILURE, str(info.value)
    message = logged(FMI2_ERROR)
    for word in words:
        assert word in message, f"{word!r} not in the log: {message}"
    after = outputs(inst)  # no garbage: the last valid outputs
    np.testing.assert_array_equal(after, before)
    inst.freeInstance()
    assert_process_still_runs_the_fmu(md, unzipped, other)
    free(other)


def test_simulate_fmu_raises_on_nan_input(fmu, md, unzipped):
    signal = input_signal(((0, (0.01, 0.0, 0.0)), (500, (math.nan, 0.0, 0.0))), 1.0)
    with pytest.raises(FMICallException) as info:
        simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.01, input=signal,
                     debug_logging=True, model_description=md)
    assert info.value.status == PYTHONFMU_FAILURE
    assert "girder.a" in logged(FMI2_ERROR) and "t = 0.5" in logged(FMI2_ERROR)
    assert_process_still_runs_the_fmu(md, unzipped)


def test_misuse_is_an_error(md, unzipped, vr):
    inst = instance(md, unzipped)
    step(inst, 0.0, 0.01)
    fmi_error(inst.doStep, currentCommunicationPoint=5.0, communicationStepSize=0.01)
    assert "the FMU is at t = 0.01" in logged(FMI2_ERROR)
    fmi_error(inst.doStep, currentCommunicationPoint=0.01, communicationStepSize=-0.01)
    fmi_error(inst.setReal, [vr["rope1.EA"]], [1e4])        # fixed parameter after init
    assert "rope1.EA is fixed" in logged(FMI2_ERROR)
    fmi_error(inst.setReal, [vr["cargo.z"]], [1.0])         # an output
    fmi_error(inst.setReal, [vr["girder.modes"]], [1.0])    # wrong type
    fmi_error(inst.getInteger, [vr["girder.L"]])
    fmi_error(inst.getReal, [10_000])                       # no such variable
    assert "value reference 10000" in logged(FMI2_ERROR)
    fmi_error(inst.deSerializeFMUstate, b"not a state")
    assert np.all(np.isfinite(step(inst, 0.01, 0.01)))  # still usable after these failed calls
    free(inst)

    early = instance(md, unzipped, initialize=False)
    fmi_error(early.doStep, currentCommunicationPoint=0.0, communicationStepSize=0.01)
    early.freeInstance()
    assert_process_still_runs_the_fmu(md, unzipped)


def test_do_step_takes_zero_and_rounded_steps_and_refuses_bad_ones(md, unzipped, vr):
    """A step of 0 changes nothing; a start time off the FMU's by rounding (1e-9 relative) is
    its time; a step that is not finite or negative is an error naming it."""
    inst = instance(md, unzipped)
    out = step(inst, 0.0, 0.01, (0.01, 0.0, 0.0))
    inst.setReal([vr["girder.a"]], [0.5])
    inst.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.0)
    np.testing.assert_array_equal(outputs(inst), out)
    for h in (math.nan, math.inf, -0.01):
        LOG.clear()
        fmi_error(inst.doStep, currentCommunicationPoint=0.01, communicationStepSize=h)
        assert f"fmi2DoStep: invalid communication step size {h!r} s" in logged(FMI2_ERROR)
    t = 0.01 + 1e-12
    inst.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
    model = CraneModel(Parameters())
    model.advance(0.01, (0.01, 0.0, 0.0))
    model.advance(t + 0.01, (0.5, 0.0, 0.0))
    np.testing.assert_array_equal(outputs(inst), model.outputs())
    free(inst)


def test_fast_path_serves_only_what_the_slave_would(md, unzipped, vr):
    """In step mode the FMU binary serves fmi2GetReal of Real variables and fmi2SetReal of
    inputs from the slave's value buffer, without calling Python. A call that is not entirely
    on that path goes to the slave and fails as it always did, with its message: setting a
    parameter, an output or a variable of another type, an unknown value reference, also
    after valid ones in the same call; Integer and Boolean calls never take it."""
    inst = instance(md, unzipped)
    step(inst, 0.0, 0.01, (0.01, 0.0, 0.0))
    before = outputs(inst)
    z = float(before[OUTPUT_NAMES.index("cargo.z")])
    assert inst.getReal([vr["girder.a"], vr["rope1.EA"], vr["cargo.z"]]) == [0.01, 2800.0, z]
    inst.setReal([vr["trolley2.a"], vr["girder.a"]], [0.03, 0.02])
    assert inst.getReal([vr["girder.a"], vr["trolley1.a"], vr["trolley2.a"]]) == [0.02, 0.0, 0.03]
    for vrs, words in [
        ([vr["girder.a"], vr["rope1.EA"]], "fmi2SetReal: ElasticDualTrolleyCrane.FmuError: parameter rope1.EA is fixed"),
        ([vr["girder.a"], vr["cargo.z"]], "cargo.z is an output and cannot be set"),
        ([vr["girder.a"], 10_000], "no variable has value reference 10000"),
        ([vr["girder.modes"]], "variable girder.modes (value reference 4) is Integer, not Real"),
    ]:
        LOG.clear()
        fmi_error(inst.setReal, vrs, [0.02] * len(vrs))
        assert words in logged(FMI2_ERROR)
    for vrs, words in [
        ([vr["cargo.z"], 10_000], "fmi2GetReal: ElasticDualTrolleyCrane.FmuError: no variable has value reference 10000"),
        ([vr["cargo.z"], vr["init.equilibrium"]], "init.equilibrium (value reference 26) is Boolean, not Real"),
    ]:
        LOG.clear()
        fmi_error(inst.getReal, vrs)
        assert words in logged(FMI2_ERROR)
    fmi_error(inst.setInteger, [vr["girder.a"]], [1])
    assert "girder.a (value reference 27) is Real, not Integer" in logged(FMI2_ERROR)
    assert inst.getInteger([vr["girder.modes"]]) == [3]
    assert inst.getBoolean([vr["init.equilibrium"]]) == [True]
    np.testing.assert_array_equal(outputs(inst), before)  # the failed calls changed nothing
    model = CraneModel(Parameters())
    model.advance(0.01, (0.01, 0.0, 0.0))
    model.advance(0.02, (0.02, 0.0, 0.03))
    np.testing.assert_array_equal(step(inst, 0.01, 0.01, (0.02, 0.0, 0.03)), model.outputs())
    inst.terminate()  # no fast path after terminate: the slave answers
    np.testing.assert_array_equal(outputs(inst), model.outputs())
    fmi_error(inst.doStep, currentCommunicationPoint=0.02, communicationStepSize=0.01)
    assert "fmi2DoStep called in terminated mode" in logged(FMI2_ERROR)
    inst.freeInstance()


def test_restored_state_brings_back_its_mode(md, unzipped, vr):
    """A state saved in initialization mode, restored into an instance in step mode, puts it
    back into initialization mode (parameters settable, doStep refused, the fast path off);
    a state saved in step mode brings step mode back."""
    inst = instance(md, unzipped, initialize=False)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    init_state = inst.getFMUstate()
    inst.exitInitializationMode()
    step(inst, 0.0, 0.01, (0.02, 0.0, 0.0))
    step_state, step_outputs = inst.getFMUstate(), outputs(inst)

    inst.setFMUstate(init_state)
    set_values(inst, md, {"cargo.m": 2.0})
    fmi_error(inst.doStep, currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert "fmi2DoStep called in initialization mode" in logged(FMI2_ERROR)
    model = CraneModel(parameters({"cargo.m": 2.0}))
    np.testing.assert_array_equal(outputs(inst), model.outputs())  # initial unknowns, for cargo.m = 2
    inst.exitInitializationMode()
    model.advance(0.01, (0.02, 0.0, 0.0))
    np.testing.assert_array_equal(step(inst, 0.0, 0.01, (0.02, 0.0, 0.0)), model.outputs())

    inst.setFMUstate(step_state)
    np.testing.assert_array_equal(outputs(inst), step_outputs)
    fmi_error(inst.setReal, [vr["cargo.m"]], [3.0])
    assert "cargo.m is fixed" in logged(FMI2_ERROR)
    inst.freeFMUstate(init_state)
    inst.freeFMUstate(step_state)
    free(inst)


LIBCOSIM_ERROR = r"""
import json, math, sys
from libcosimpy._internal import get_last_error_message
from libcosimpy.CosimEnums import CosimExecutionState
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

fmu, vr_in, vr_y = json.loads(sys.stdin.read())
log_output_level(CosimLogLevel.WARNING)

def execution(name):
    ex = CosimExecution.from_step_size(step_size=10_000_000)
    slave = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name=name))
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    ex.add_manipulator(manipulator)
    ex.add_observer(observer)
    return ex, slave, manipulator, observer

bad, s1, m1, o1 = execution("bad")
good, s2, m2, o2 = execution("good")
m2.slave_real_values(s2, [vr_in], [0.1])
ok = bad.step(10) and good.step(10)
m1.slave_real_values(s1, [vr_in], [math.nan])
failed_step = bad.step(1)
status = CosimExecutionState(bad.status().state).name
message = get_last_error_message()
good_after = good.step(10)
y_good = o2.last_real_values(s2, [vr_y])[0]
new, s3, m3, o3 = execution("new")
new_ok = new.step(20)
print(json.dumps({"ok": ok, "failed_step": failed_step, "status": status, "message": message,
                  "good_after": good_after, "y_good": y_good, "new_ok": new_ok}))
"""


def test_libcosim_reports_a_model_error_and_goes_on(fmu, vr):
    """NaN input under libcosim: the step fails with a model error carrying the message,
    another execution in the process goes on, a new one runs, and the process exits cleanly."""
    done = subprocess.run([sys.executable, "-c", LIBCOSIM_ERROR],
                          input=json.dumps([str(fmu), vr["girder.a"], vr["girder.y"]]),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"libcosim host died (exit {done.returncode}):\n{done.stderr}"
    r = json.loads(done.stdout.strip().splitlines()[-1])
    assert r["ok"] and not r["failed_step"]
    assert r["status"] == "ERROR"
    assert "girder.a" in r["message"] and "not finite" in r["message"]
    assert "status=error" in done.stdout + done.stderr  # libcosim's log shows the FMU's message as an error
    assert r["good_after"] and r["new_ok"]
    assert r["y_good"] == pytest.approx(0.5 * 0.1 * 0.2 ** 2, rel=1e-9)
