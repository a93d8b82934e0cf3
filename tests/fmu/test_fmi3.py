"""The FMI 3.0 standalone FMU: the same C core behind fmi3Functions.c.

It must validate clean, declare the same variables as the FMI 2.0 FMUs in FMI 3 types, give
the FMI 2.0 standalone FMU's results (fmpy's simulate_fmu and FMU3Slave calls), continue
bit for bit from saved and serialized states, run as a Windows DLL under wine, and report
every failure as fmi3Error with a message naming the variable. (Its binaries' glibc and DLL
checks are in test_standalone_fmu.py, with the FMI 2.0 FMU's.)
"""
from __future__ import annotations

import math
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.simulation import apply_start_values, instantiate_fmu
from fmpy.validation import validate_fmu

import crane
from crane_build.description import FMI3_TIME_VR
from support.standalone import (DT, ERROR, GIRDER_TRAVEL, LOG, VARIANTS, compile_linux_host,
                                compile_windows_host, fmi3_logger, fmi_loop, host_arguments,
                                input_signal, logged, max_error, parse_host, step_inputs, write_inputs)

IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]


@pytest.fixture(autouse=True)
def clear_log():
    LOG.clear()


@pytest.fixture(scope="module")
def md(fmi3_fmu):
    return read_model_description(str(fmi3_fmu))


@pytest.fixture(scope="module")
def unzipped(fmi3_fmu, tmp_path_factory) -> str:
    return extract(str(fmi3_fmu), str(tmp_path_factory.mktemp("fmi3")))


@pytest.fixture(scope="module")
def fmi2_md(standalone_fmu):
    return read_model_description(str(standalone_fmu))


@pytest.fixture(scope="module")
def fmi2_unzipped(standalone_fmu, tmp_path_factory) -> str:
    return extract(str(standalone_fmu), str(tmp_path_factory.mktemp("fmi2")))


def instance(md, unzipped, start_values=None, initialize=True):
    slave = instantiate_fmu(unzipped, md, debug_logging=True, logger=fmi3_logger)
    if initialize:
        assert apply_start_values(slave, md, start_values or {}) == {}
        slave.enterInitializationMode(startTime=0.0)
        slave.exitInitializationMode()
    return slave


def step(slave, t, h, accel=(0.0, 0.0, 0.0)) -> np.ndarray:
    slave.setFloat64(IN_VR, list(accel))
    slave.doStep(t, h)
    return np.array(slave.getFloat64(OUT_VR))


def fmi_error(call, *args):
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == ERROR, str(info.value)


# --------------------------------------------------------------------------- the description

def test_valid_with_the_fmi2_fmus_variables_in_fmi3_types(md, fmi2_md, fmi3_fmu):
    """fmpy validates it clean; the variables are the FMI 2.0 FMU's (names, value references,
    causality, variability, units and display units, ranges, starts, descriptions) as
    Float64, Int32 and Boolean, plus the independent variable time; outputs and initial
    unknowns in ModelStructure; co-simulation capabilities declared."""
    assert validate_fmu(str(fmi3_fmu)) == []
    assert md.fmiVersion == "3.0"
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    three = {v.name: v for v in md.modelVariables}
    assert three.pop("time").causality == "independent" and md.modelVariables[0].valueReference == FMI3_TIME_VR
    assert list(three) == [v.name for v in fmi2_md.modelVariables]
    for v2 in fmi2_md.modelVariables:
        v3 = three[v2.name]
        assert v3.type == types[v2.type], v2.name
        for attr in ("valueReference", "causality", "variability", "initial", "description", "unit",
                     "displayUnit", "min", "max", "start"):
            a, b = getattr(v3, attr), getattr(v2, attr)
            if attr in ("min", "max", "start") and a is not None and b is not None:
                a, b = float(a) if v3.type != "Boolean" else a, float(b) if v2.type != "Boolean" else b
            assert a == b, (v2.name, attr, a, b)
    outputs = [o.vr for o in crane.OUTPUTS]
    assert [u.variable.valueReference for u in md.outputs] == outputs
    assert [u.variable.valueReference for u in md.initialUnknowns] == outputs
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.needsExecutionTool and not cs.hasEventMode
    assert {u.name for u in md.unitDefinitions} >= {"m", "rad", "N", "s"}
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    assert [d.name for d in rad.displayUnits] == ["deg"]
    with zipfile.ZipFile(fmi3_fmu) as z:
        assert sorted(z.namelist()) == ["binaries/x86_64-linux/ElasticDualTrolleyCrane.so",
                                        "binaries/x86_64-windows/ElasticDualTrolleyCrane.dll",
                                        "modelDescription.xml"]


# --------------------------------------------------------------------------- results

def test_baseline_equals_the_fmi2_fmu(md, unzipped, fmi2_md, fmi2_unzipped, fmi3_fmu, standalone_fmu):
    """The paper's baseline, 60 s: simulate_fmu and a loop of FMU3Slave calls give the FMI
    2.0 standalone FMU's results to 1e-12."""
    signal = input_signal(GIRDER_TRAVEL, 60.0)
    three, two = (simulate_fmu(str(f), stop_time=60.0, output_interval=DT, input=signal)
                  for f in (fmi3_fmu, standalone_fmu))
    assert len(three) == len(two) == 6001
    err, name = max_error(three, two)
    assert err <= 1e-12, f"simulate_fmu, FMI 3 vs FMI 2: {name} differs by {err:.3g}"
    start_values, pieces = VARIANTS["asymmetric"]
    looped3 = fmi_loop(unzipped, md, start_values, pieces, 60.0)
    looped2 = fmi_loop(fmi2_unzipped, fmi2_md, start_values, pieces, 60.0)
    err, name = max_error(looped3, looped2)
    assert err <= 1e-12, f"FMU3Slave calls, FMI 3 vs FMI 2: {name} differs by {err:.3g}"
    assert abs(three["girder.y"][-1] - 0.133 * 45.0) < 1e-9


def test_states_continue_bit_for_bit(md, unzipped):
    """fmi3GetFMUState/SetFMUState and Serialize/Deserialize (into another instance, prepared
    with other parameters) repeat the steps bit for bit; time is read from the state."""
    a = instance(md, unzipped, {"init.thetaX1": 0.03, "rope.modes": 2})
    for k in range(100):
        step(a, k * DT, DT, (0.02, 0.01, 0.0))
    state = a.getFMUState()
    data = a.serializeFMUState(state)
    expected = [step(a, (100 + k) * DT, DT, (-0.01, 0.0, 0.02)) for k in range(150)]
    assert a.getFloat64([FMI3_TIME_VR]) == [pytest.approx(2.5, abs=1e-12)]
    a.setFMUState(state)
    assert a.getFloat64([FMI3_TIME_VR]) == [pytest.approx(1.0, abs=1e-12)]
    again = [step(a, (100 + k) * DT, DT, (-0.01, 0.0, 0.02)) for k in range(150)]
    b = instance(md, unzipped, {"cargo.m": 2.0})
    b.setFMUState(b.deserializeFMUState(data))
    other = [step(b, (100 + k) * DT, DT, (-0.01, 0.0, 0.02)) for k in range(150)]
    np.testing.assert_array_equal(np.array(again), np.array(expected))
    np.testing.assert_array_equal(np.array(other), np.array(expected))
    a.freeFMUState(state)
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_fmi2_state_continues_in_the_fmi3_fmu(md, unzipped, fmi2_md, fmi2_unzipped):
    """Both standalone FMUs serialize the same state format: a state of the FMI 2.0 FMU,
    deserialized by the FMI 3.0 FMU, continues exactly as in the FMI 2.0 FMU."""
    two = instantiate_fmu(fmi2_unzipped, fmi2_md)
    two.setupExperiment(startTime=0.0)
    two.enterInitializationMode()
    two.exitInitializationMode()
    for k in range(50):
        two.setReal(IN_VR, [0.02, 0.0, 0.01])
        two.doStep(k * DT, DT)
    data = two.serializeFMUstate(two.getFMUstate())
    expected = []
    for k in range(50, 100):
        two.setReal(IN_VR, [0.0, 0.01, 0.0])
        two.doStep(k * DT, DT)
        expected.append(two.getReal(OUT_VR))
    three = instance(md, unzipped)
    three.setFMUState(three.deserializeFMUState(data))
    got = [list(step(three, k * DT, DT, (0.0, 0.01, 0.0))) for k in range(50, 100)]
    np.testing.assert_array_equal(np.array(got), np.array(expected))
    for s in (two, three):
        s.terminate()
        s.freeInstance()


def test_win64_dll_under_wine_equals_linux(md, unzipped, wine, tmp_path_factory):
    """The x86_64-windows DLL in an FMI 3 C host cross-compiled for Windows, under wine: 1000
    steps with a saved, restored and deserialized state, within 1e-12 of the Linux binary in
    the same host compiled for Linux."""
    work = tmp_path_factory.mktemp("fmi3_hosts")
    inputs = write_inputs(work / "inputs.csv", step_inputs(GIRDER_TRAVEL, 1000))
    linux = compile_linux_host(3, work / "standalone_host3")
    windows = compile_windows_host(3, work / "standalone_host3.exe")
    done = subprocess.run([str(linux), *host_arguments(md, unzipped, str(inputs), save_at=400)],
                          env={"PATH": "/usr/bin:/bin"}, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    on_linux, flags = parse_host(done.stdout)
    assert flags["RESTORE_EQUAL"] == ["1"] and flags["DESERIALIZE_EQUAL"] == ["1"]
    done = wine.run(windows, host_arguments(md, wine.path(unzipped), wine.path(inputs), save_at=400))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    on_windows, flags = parse_host(done.stdout)
    assert flags["RESTORE_EQUAL"] == ["1"] and flags["DESERIALIZE_EQUAL"] == ["1"]
    err, name = max_error(on_windows, on_linux)
    print(f"x86_64-windows under wine vs x86_64-linux: {err:.2e} ({name})")
    assert len(on_windows["time"]) == 1001 and err <= 1e-12, (name, err)


# --------------------------------------------------------------------------- errors

@pytest.mark.parametrize("name, value, words", [
    ("rope1.EA", -1.0, ["fmi3ExitInitializationMode: initialization failed", "rope1.EA", "-1.0", "[1, 1e+13] N"]),
    ("girder.modes", 11, ["girder.modes", "11", "[0, 10]"]),
    ("g", math.nan, ["g", "nan", "finite"]),
])
def test_bad_parameter_fails_initialization(md, unzipped, name, value, words):
    bad = instance(md, unzipped, initialize=False)
    assert apply_start_values(bad, md, {name: value}) == {}
    bad.enterInitializationMode(startTime=0.0)
    fmi_error(bad.exitInitializationMode)
    for word in words:
        assert word in logged(ERROR), f"{word!r} not in {logged()!r}"
    bad.freeInstance()


@pytest.mark.parametrize("accel, words", [
    ((math.nan, 0.0, 0.0), ["fmi3DoStep from t = 0.1 s failed", "girder.a", "nan"]),
    ((0.0, 0.0, 1.0e6), ["trolley2 leaves the girder", "trolley2.a = 1000000.0 speeds it up"]),
])
def test_bad_input_fails_the_step_and_changes_nothing(md, unzipped, accel, words):
    slave = instance(md, unzipped)
    for k in range(10):
        step(slave, k * DT, DT, (0.01, 0.0, 0.0))
    before = slave.getFloat64(OUT_VR)
    fmi_error(step, slave, 0.1, DT, accel)
    for word in words:
        assert word in logged(ERROR), f"{word!r} not in {logged()!r}"
    assert slave.getFloat64(OUT_VR) == before
    slave.terminate()
    slave.freeInstance()


def test_misuse_is_refused_with_a_message(md, unzipped):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    early = instance(md, unzipped, initialize=False)
    for call, args, words in [
        (early.doStep, (0.0, DT), "fmi3DoStep called in instantiated mode"),
        (early.exitInitializationMode, (), "fmi3ExitInitializationMode called in instantiated mode"),
        (early.getFloat64, ([vr["cargo.z"]],), "output cargo.z is computed in initialization mode"),
    ]:
        LOG.clear()
        fmi_error(call, *args)
        assert words in logged(ERROR), logged()
    early.freeInstance()
    slave = instance(md, unzipped)
    step(slave, 0.0, DT, (0.01, 0.0, 0.0))
    for call, args, words in [
        (slave.setFloat64, ([vr["rope1.EA"]], [1e4]), "fmi3SetFloat64: parameter rope1.EA is fixed: it can "
                                                      "be set only before fmi3ExitInitializationMode"),
        (slave.setFloat64, ([vr["cargo.z"]], [1.0]), "cargo.z is an output and cannot be set"),
        (slave.setFloat64, ([FMI3_TIME_VR], [1.0]), "time is the independent variable and cannot be set"),
        (slave.setFloat64, ([vr["girder.modes"]], [1.0]), "girder.modes (value reference 4) is Int32, not Float64"),
        (slave.getInt32, ([vr["g"]],), "variable g (value reference 21) is Float64, not Int32"),
        (slave.getUInt32, ([vr["girder.modes"]],), "girder.modes (value reference 4) is Int32, not UInt32"),
        (slave.getFloat64, ([10_000],), "fmi3GetFloat64: no variable has value reference 10000"),
        (slave.doStep, (5.0, DT), "fmi3DoStep at t = 5 s, but the FMU is at t = 0.01 s"),
        (slave.enterEventMode, (), "fmi3EnterEventMode: not supported: this FMU has no event mode"),
    ]:
        LOG.clear()
        fmi_error(call, *args)
        assert words in logged(ERROR), logged()
    assert slave.getInt32([vr["girder.modes"]]) == [3] and slave.getBoolean([vr["init.equilibrium"]]) == [True]
    slave.terminate()
    slave.freeInstance()
