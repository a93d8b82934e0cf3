"""The standalone FMU (FMI 2.0): the C core behind fmi2Functions.c, no Python at run time.

It must equal the pythonfmu FMU and the direct solve, validate clean, run in hosts without
Python (a C host, libcosim) and, as a Windows DLL, under wine; its binaries must load on old
Linux (glibc 2.17) and need nothing but Windows' own DLLs; its errors are fmi2Error with a
message naming the variable; loading it many times must not leak. The FMI 3.0 FMU, built
from the same core and sources, has its own tests (test_fmi3.py), and shares the binary
checks here.
"""
from __future__ import annotations

import math
import re
import subprocess
import sys
import struct
import textwrap
import zipfile
import zlib

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.simulation import apply_start_values, instantiate_fmu
from fmpy.validation import validate_fmu

import crane
from support.standalone import (DT, ERROR, GIRDER_TRAVEL, INPUT_NAMES, LOG, OUTPUT_NAMES, VARIANTS,
                                compile_linux_host, compile_windows_host, direct_solve, fmi_loop,
                                host_arguments, input_signal, logged, max_error, parse_host,
                                route_fmi2_log, step_inputs, write_inputs)
from support.fmi import run_libcosim

IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]


@pytest.fixture(autouse=True)
def fmi2_log():
    route_fmi2_log()


@pytest.fixture(scope="module")
def md(standalone_fmu):
    return read_model_description(str(standalone_fmu))


@pytest.fixture(scope="module")
def unzipped(standalone_fmu, tmp_path_factory) -> str:
    return extract(str(standalone_fmu), str(tmp_path_factory.mktemp("standalone")))


def instance(md, unzipped, start_values=None, t0=0.0, initialize=True):
    slave = instantiate_fmu(unzipped, md, debug_logging=True)
    if initialize:
        slave.setupExperiment(startTime=t0)
        slave.enterInitializationMode()
        assert apply_start_values(slave, md, start_values or {}) == {}
        slave.exitInitializationMode()
    return slave


def step(slave, t, h, accel=(0.0, 0.0, 0.0)) -> np.ndarray:
    slave.setReal(IN_VR, list(accel))
    slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    return np.array(slave.getReal(OUT_VR))


def fmi_error(call, *args):
    with pytest.raises(FMICallException) as info:
        call(*args)
    assert info.value.status == ERROR, str(info.value)


# --------------------------------------------------------------------------- the FMUs

FMUTOOL = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.exit(fmutool())"

def test_standalone_fmus_are_valid(standalone_fmu, fmi3_fmu):
    """fmpy's validation and fmu-manipulation-toolbox's checks report nothing."""
    for fmu in (standalone_fmu, fmi3_fmu):
        assert validate_fmu(str(fmu)) == [], fmu.name
        done = subprocess.run([sys.executable, "-c", FMUTOOL, "-input", str(fmu), "-check"],
                              capture_output=True, text=True)
        report = done.stdout + done.stderr
        assert done.returncode == 0, report
        assert "No semantic error" in report and "seems to be compliant" in report, report
        assert not re.search(r"\b(ERROR|WARNING)\b", report), report


def test_same_variables_as_the_pythonfmu_fmu_with_the_tables_ranges(md, crane_md, standalone_fmu):
    """Names, value references, types, causalities, units, starts, ranges and descriptions
    are the tables' in both FMI 2.0 FMUs; min/max where the model enforces a range."""
    specs = {s.name: s for s in crane.PARAMETERS}
    for description in (md, crane_md):
        variables = {v.name: v for v in description.modelVariables}
        assert set(variables) == set(specs) | set(INPUT_NAMES) | set(OUTPUT_NAMES)
        for name, s in specs.items():
            v = variables[name]
            assert (v.valueReference, v.type, v.causality, v.variability) == (s.vr, s.kind, "parameter", "fixed")
            assert v.description == s.description
            for bound, declared in (("min", s.min), ("max", s.max)):
                value = getattr(v, bound)
                assert (value is None) == (declared is None or s.kind == "Boolean"), (name, bound)
                if value is not None:
                    assert float(value) == float(declared), (name, bound)
        for o in (*crane.INPUTS, *crane.OUTPUTS):
            v = variables[o.name]
            assert (v.valueReference, v.type, v.unit) == (o.vr, "Real", o.unit)
    assert [(v.name, v.valueReference) for v in md.modelVariables] == \
        [(v.name, v.valueReference) for v in crane_md.modelVariables]
    assert md.coSimulation.needsExecutionTool is False
    assert crane_md.coSimulation.needsExecutionTool is True
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert md.guid != crane_md.guid
    with zipfile.ZipFile(standalone_fmu) as z:
        assert sorted(z.namelist()) == ["binaries/linux64/ElasticDualTrolleyCrane.so",
                                        "binaries/win64/ElasticDualTrolleyCrane.dll", "modelDescription.xml"]


# Windows' own DLLs: the kernel and the Universal C Runtime (its api-ms-win-crt-* API sets,
# part of Windows since Windows 10), or the old system C runtime.
SYSTEM_DLL = re.compile(r"(kernel32|ucrtbase|msvcrt|api-ms-win-crt-[a-z]+-l1-1-0)\.dll", re.I)


@pytest.mark.parametrize("which", ["fmi2", "fmi3"])
def test_binaries_load_on_old_linux_and_plain_windows(which, standalone_fmu, fmi3_fmu, tmp_path):
    """The .so needs no glibc symbol newer than 2.17 and exports only FMI functions; the DLL
    imports only Windows system DLLs."""
    fmu = standalone_fmu if which == "fmi2" else fmi3_fmu
    folder = extract(str(fmu), str(tmp_path))
    linux, windows = ("linux64", "win64") if which == "fmi2" else ("x86_64-linux", "x86_64-windows")
    so = f"{folder}/binaries/{linux}/ElasticDualTrolleyCrane.so"
    dll = f"{folder}/binaries/{windows}/ElasticDualTrolleyCrane.dll"
    symbols = subprocess.run(["readelf", "--dyn-syms", "-W", so], capture_output=True, text=True, check=True).stdout
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"@GLIBC_([0-9.]+)", symbols)}
    assert versions and max(versions) <= (2, 17), sorted(versions)
    exported = set(re.findall(r"\bFUNC\s+GLOBAL\s+DEFAULT\s+\d+\s+(\w+)", symbols))
    assert exported and all(name.startswith(which) for name in exported), sorted(exported)
    assert {f"{which}DoStep", f"{which}GetFMUstate" if which == "fmi2" else "fmi3GetFMUState"} <= exported
    needed = re.findall(r"NEEDED.*\[(.+)\]", subprocess.run(["readelf", "-d", so], capture_output=True,
                                                           text=True, check=True).stdout)
    assert set(needed) <= {"libc.so.6", "libm.so.6"}, needed
    imports = re.findall(r"DLL Name: (\S+)", subprocess.run(["objdump", "-p", dll], capture_output=True,
                                                            text=True, check=True).stdout)
    assert imports and all(SYSTEM_DLL.fullmatch(name) for name in imports), imports


# --------------------------------------------------------------------------- equal results

@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_equals_pythonfmu_fmu_and_direct_solve(variant, standalone_fmu, crane_fmu, md, unzipped):
    """60 s at 10-ms steps in fmpy: the standalone FMU equals the pythonfmu FMU (both run by
    simulate_fmu) and the direct solve of the model (the FMU stepped by fmpy's FMI calls at
    the direct solve's times and inputs) to 1e-12 (m, rad; other units relative)."""
    start_values, pieces = VARIANTS[variant]
    signal = input_signal(pieces, 60.0)
    standalone, pythonfmu = (simulate_fmu(str(fmu), stop_time=60.0, output_interval=DT, input=signal,
                                          start_values=start_values)
                             for fmu in (standalone_fmu, crane_fmu))
    assert len(standalone) == len(pythonfmu) == 6001
    looped = fmi_loop(unzipped, md, start_values, pieces, 60.0)
    reference = direct_solve(start_values, pieces, 60.0)
    for a, b, what in ((standalone, pythonfmu, "the pythonfmu FMU"), (looped, reference, "the direct solve")):
        err, name = max_error(a, b)
        print(f"{variant}: standalone FMU vs {what}: {err:.2e} ({name})")
        assert err <= 1e-12, f"{variant}: standalone FMU vs {what}: {name} differs by {err:.3g}"
    assert abs(standalone["girder.y"][-1] - 0.133 * 45.0) < 1e-9


# --------------------------------------------------------------------------- hosts without Python

@pytest.fixture(scope="module")
def baseline_inputs(tmp_path_factory):
    """10 s of the paper's girder travel, one row per 10-ms step, for the C hosts."""
    return write_inputs(tmp_path_factory.mktemp("inputs") / "baseline.csv",
                        step_inputs(GIRDER_TRAVEL, 1000))


@pytest.fixture(scope="module")
def linux_run(md, unzipped, baseline_inputs, tmp_path_factory):
    """The Linux C host, started with a clean environment (no Python on its PATH, no
    PYTHON* variables): 1000 steps, the state saved at step 400, restored and deserialized."""
    host = compile_linux_host(2, tmp_path_factory.mktemp("host") / "standalone_host2")
    done = subprocess.run([str(host), *host_arguments(md, unzipped, str(baseline_inputs), save_at=400),
                           "--check-maps"], env={"PATH": "/usr/bin:/bin"}, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return parse_host(done.stdout)


def test_c_host_has_no_python_and_equals_fmpy(md, unzipped, linux_run):
    """No libpython is mapped in the C host's process after instantiation and after the run;
    its results are fmpy's, bit for bit; saved, restored and deserialized states repeat the
    run bit for bit."""
    result, flags = linux_run
    maps = flags["MAPS_LIBPYTHON"]
    assert len(maps) == 2 and all(re.fullmatch(r"(instantiated|after-run) 0 of \d+", m) for m in maps), maps
    assert flags["RESTORE_EQUAL"] == ["1"] and flags["DESERIALIZE_EQUAL"] == ["1"]
    looped = fmi_loop(unzipped, md, {}, GIRDER_TRAVEL, 10.0)
    for name in ("time", *OUTPUT_NAMES):
        np.testing.assert_array_equal(result[name], looped[name], err_msg=name)


def test_win64_dll_under_wine_equals_linux(md, unzipped, baseline_inputs, linux_run, wine,
                                           tmp_path_factory):
    """The Windows DLL in a Windows C host (cross-compiled, run by wine): instantiate,
    initialize, 1000 steps, state save/restore and serialize, terminate; its outputs equal
    the Linux binary's bit for bit (the core uses no elementary function of the C library,
    whose Windows runtime, here wine's, is not glibc)."""
    host = compile_windows_host(2, tmp_path_factory.mktemp("winhost") / "standalone_host2.exe")
    args = host_arguments(md, wine.path(unzipped), wine.path(baseline_inputs), save_at=400)
    done = wine.run(host, args)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    result, flags = parse_host(done.stdout)
    assert flags["RESTORE_EQUAL"] == ["1"] and flags["DESERIALIZE_EQUAL"] == ["1"] and "DONE" in flags
    err, name = max_error(result, linux_run[0])
    print(f"win64 under wine vs linux64: {err:.2e} ({name})")
    assert len(result["time"]) == 1001 and err == 0, (name, err)


# the validation crane at N = 7, M = 3: the rope's sine shapes and the stiff method
STIFF_CRANE = {**VARIANTS["stiff"][0], "girder.modes": 7, "rope.modes": 3}


@pytest.mark.parametrize("method", [0, 1])
def test_win64_dll_under_wine_equals_linux_bit_for_bit(method, md, unzipped, baseline_inputs, wine,
                                                       tmp_path_factory):
    """The validation crane at N = 7, M = 3 in the Windows DLL under wine and in the Linux
    binary, by the automatic choice (the stiff method, RADAU5) and by the explicit method:
    the same bits, since the core uses no elementary function of the C library (detmath.c);
    with the C library's sin, cos and pow they differed from the second step on."""
    values = {**STIFF_CRANE, "solver.method": method}
    expected_method = "stiff" if method == 0 else "explicit"
    assert crane.Equations(crane.Parameters.from_fmi(values)).solver()["method"] == expected_method
    args = dict(start_values=values, stop=5.0)
    linux = compile_linux_host(2, tmp_path_factory.mktemp("host") / "standalone_host2")
    done = subprocess.run([str(linux), *host_arguments(md, unzipped, str(baseline_inputs), **args)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    expected = parse_host(done.stdout)[0]
    host = compile_windows_host(2, tmp_path_factory.mktemp("winhost") / "standalone_host2.exe")
    done = wine.run(host, host_arguments(md, wine.path(unzipped), wine.path(baseline_inputs), **args))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    result = parse_host(done.stdout)[0]
    assert len(result["time"]) == 501
    for name in ("time", *OUTPUT_NAMES):
        np.testing.assert_array_equal(result[name], expected[name], err_msg=name)


def test_libcosim_equals_fmpy_bit_for_bit(standalone_fmu):
    """libcosim (a C++ importer, times from nanosecond counts, inputs set only where they
    change) runs 20 s of the girder travel with the same bits as fmpy's simulate_fmu (times
    k h, its input signal interpolated at every point, one unit in the last place off at
    some): the core rounds the times to whole nanoseconds and integrates a held input with
    its held value (docs/model.md, "Integrator"). Before, 5.9e-10 of a range apart."""
    values = run_libcosim(standalone_fmu, GIRDER_TRAVEL, IN_VR[0], OUT_VR, 20.0)["values"]
    result = {n: np.array(v) for n, v in zip(OUTPUT_NAMES, values)}
    reference = simulate_fmu(str(standalone_fmu), stop_time=20.0, output_interval=DT,
                             input=input_signal(GIRDER_TRAVEL, 20.0))[1:]
    assert len(result["cargo.z"]) == len(reference) == 2000
    for name in OUTPUT_NAMES:
        np.testing.assert_array_equal(result[name], reference[name], err_msg=name)


# --------------------------------------------------------------------------- states

def test_state_of_one_instance_continues_bit_for_bit_in_another(md, unzipped):
    """A state saved (and serialized) by one instance continues, in an instance prepared
    with other parameters, exactly as the first instance does."""
    a = instance(md, unzipped, {"rope1.EA": 2.8e4, "init.thetaY1": 0.02})
    b = instance(md, unzipped, {"cargo.m": 2.0})
    for k in range(100):
        step(a, k * DT, DT, (0.02, 0.01, 0.0))
    saved = a.serializeFMUstate(a.getFMUstate())
    expected = [step(a, (100 + k) * DT, DT, (-0.01, 0.0, 0.02)) for k in range(200)]
    b.setFMUstate(b.deSerializeFMUstate(saved))
    got = [step(b, (100 + k) * DT, DT, (-0.01, 0.0, 0.02)) for k in range(200)]
    np.testing.assert_array_equal(np.array(got), np.array(expected))
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_state_of_another_version_is_refused(md, unzipped):
    """The serialized state's header (magic, format version, variable layout, model size)
    must be this FMU's: anything else is refused with a message, and changes nothing."""
    slave = instance(md, unzipped)
    before = step(slave, 0.0, DT, (0.02, 0.0, 0.0))
    data = bytearray(slave.serializeFMUstate(slave.getFMUstate()))
    for offset, words in ((32, "another version of this FMU (state format 1"),   # format version
                          (36, "another version of this FMU"),                   # variable layout
                          (0, "not a serialized state of this FMU")):            # magic
        bad = bytearray(data)
        bad[offset] ^= 3
        # as another build would write it: with its own valid checksum (zlib's CRC-32)
        bad[-4:] = struct.pack("<I", zlib.crc32(bytes(bad[:-4])))
        LOG.clear()
        fmi_error(slave.deSerializeFMUstate, bytes(bad))
        assert words in logged(ERROR), logged()
    LOG.clear()
    fmi_error(slave.deSerializeFMUstate, bytes(data[:-8]))
    assert "truncated or corrupt" in logged(ERROR)
    np.testing.assert_array_equal(slave.getReal(OUT_VR), before)
    slave.terminate()
    slave.freeInstance()


# --------------------------------------------------------------------------- errors

@pytest.mark.parametrize("name, value, words", [
    ("rope1.EA", -1.0, ["fmi2ExitInitializationMode: initialization failed", "rope1.EA", "-1.0", "[1, 1e+13] N"]),
    ("girder.modes", 11, ["girder.modes", "11", "[0, 10]"]),
    ("trolley2.x0", 12.0, ["trolley2.x0", "12.0", "[0, girder.L = 10.5]"]),
    ("g", math.nan, ["g", "nan", "finite"]),
])
def test_bad_parameter_fails_initialization(md, unzipped, name, value, words):
    bad = instance(md, unzipped, initialize=False)
    bad.setupExperiment(startTime=0.0)
    bad.enterInitializationMode()
    assert apply_start_values(bad, md, {name: value}) == {}
    fmi_error(bad.exitInitializationMode)
    for word in words:
        assert word in logged(ERROR), f"{word!r} not in {logged()!r}"
    bad.freeInstance()


@pytest.mark.parametrize("accel, words", [
    ((math.nan, 0.0, 0.0), ["fmi2DoStep from t = 0.1 s failed", "girder.a", "nan"]),
    ((0.0, math.inf, 0.0), ["trolley1.a", "inf"]),
    ((0.0, 0.0, 1.0e6), ["trolley2 leaves the girder", "trolley2.a = 1000000.0 speeds it up"]),
    ((1.0e9, 0.0, 0.0), ["fmi2DoStep from t = 0.1 s failed"]),     # the solution diverges
])
def test_bad_input_fails_the_step_and_changes_nothing(md, unzipped, accel, words):
    slave = instance(md, unzipped)
    for k in range(10):
        step(slave, k * DT, DT, (0.01, 0.0, 0.0))
    before = slave.getReal(OUT_VR)
    fmi_error(step, slave, 0.1, DT, accel)
    for word in words:
        assert word in logged(ERROR), f"{word!r} not in {logged()!r}"
    assert slave.getReal(OUT_VR) == before
    after = step(slave, 0.1, DT, (0.01, 0.0, 0.0))   # the instance goes on from where it was
    assert np.all(np.isfinite(after)) and list(after) != before
    slave.terminate()
    slave.freeInstance()


def test_misuse_is_refused_with_a_message(md, unzipped):
    """Calls in the wrong state, unknown value references, setting an output, a fixed
    parameter after initialization or a variable of another type: fmi2Error, nothing changed."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    early = instance(md, unzipped, initialize=False)
    for call, args, words in [
        (early.doStep, (0.0, DT), "fmi2DoStep called in instantiated mode"),
        (early.getReal, ([vr["cargo.z"]],), "output cargo.z is computed in initialization mode"),
        (early.exitInitializationMode, (), "fmi2ExitInitializationMode called in instantiated mode"),
        (early.terminate, (), "fmi2Terminate called in instantiated mode"),
    ]:
        LOG.clear()
        fmi_error(call, *args)
        assert words in logged(ERROR), logged()
    early.freeInstance()

    slave = instance(md, unzipped)
    out = step(slave, 0.0, DT, (0.01, 0.0, 0.0))
    for call, args, words in [
        (slave.setReal, ([vr["rope1.EA"]], [1e4]), "fmi2SetReal: parameter rope1.EA is fixed: it can be "
                                                  "set only before fmi2ExitInitializationMode (tried 1e+04)"),
        (slave.setReal, ([vr["girder.a"], vr["cargo.z"]], [0.5, 1.0]), "cargo.z is an output and cannot be set"),
        (slave.setReal, ([vr["girder.modes"]], [1.0]), "variable girder.modes (value reference 4) is Integer, not Real"),
        (slave.getInteger, ([vr["girder.L"]],), "girder.L (value reference 0) is Real, not Integer"),
        (slave.getReal, ([vr["cargo.z"], 10_000],), "fmi2GetReal: no variable has value reference 10000"),
        (slave.getString, ([vr["g"]],), "variable g (value reference 21) is Real, not String"),
        (slave.doStep, (5.0, DT), "fmi2DoStep at t = 5 s, but the FMU is at t = 0.01 s"),
        (slave.doStep, (DT, -DT), "fmi2DoStep: invalid communication step size -0.01 s"),
        (slave.enterInitializationMode, (), "fmi2EnterInitializationMode called in step mode"),
        (slave.setupExperiment, (None, 1.0), "fmi2SetupExperiment called in step mode"),
    ]:
        LOG.clear()
        fmi_error(call, *args)
        assert words in logged(ERROR), logged()
    assert slave.getReal([vr["girder.a"]]) == [0.01]       # the refused call set nothing
    np.testing.assert_array_equal(slave.getReal(OUT_VR), out)
    assert slave.getInteger([vr["girder.modes"]]) == [3] and slave.getBoolean([vr["init.equilibrium"]]) == [True]
    slave.terminate()
    LOG.clear()
    fmi_error(slave.doStep, DT, DT)
    assert "fmi2DoStep called in terminated mode" in logged(ERROR)
    slave.freeInstance()


def test_range_warning_is_fmi2_warning(md, unzipped):
    """The core's warnings (outside the range the model is verified for) make the call
    return fmi2Warning with the message, logged with status warning; the run goes on."""
    slave = instance(md, unzipped, initialize=False)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    assert apply_start_values(slave, md, {"init.thetaY1": 1.3, "init.thetaY2": 1.3}) == {}
    assert slave.fmi2ExitInitializationMode(slave.component) == 1   # fmi2Warning
    assert "fmi2ExitInitializationMode: warning: rope 1 starts at a swing angle of 1.3 rad" in logged(1)
    assert np.all(np.isfinite(step(slave, 0.0, DT)))
    slave.terminate()
    slave.freeInstance()


def test_the_log_says_which_integrator_and_which_option_changes_the_model(md, unzipped):
    """At initialization the log names the method the crane got and, when modes.dampAbove is
    on, how many modes it damps from which frequency up (README, "Options that change the
    model")."""
    for values, words in (({}, "girder.modes = 3, rope.modes = 1, explicit method)"),
                          ({"girder.EIw": 4e9, "modes.dampAbove": 2.0},
                           "stiff method, modes.dampAbove = 2 Hz damps ")):
        LOG.clear()
        slave = instance(md, unzipped, values)
        assert words in logged(0), logged(0)
        slave.terminate()
        slave.freeInstance()


def test_initial_unknowns_in_initialization_mode_and_reset(md, unzipped):
    """The outputs are readable in initialization mode, for the parameters set so far; after
    fmi2Reset the instance starts over from the start values."""
    slave = instance(md, unzipped, initialize=False)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    apply_start_values(slave, md, {"cargo.m": 2.0})
    heavy = slave.getReal(OUT_VR)
    apply_start_values(slave, md, {"cargo.m": 1.05})
    assert slave.getReal(OUT_VR) != heavy
    slave.exitInitializationMode()
    reference = crane.CraneModel(crane.Parameters())
    np.testing.assert_array_equal(slave.getReal(OUT_VR), reference.outputs())
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    apply_start_values(slave, md, {"cargo.m": 2.0})
    slave.exitInitializationMode()
    assert slave.getReal(OUT_VR) == heavy
    slave.terminate()
    slave.freeInstance()


# --------------------------------------------------------------------------- memory

CYCLES = textwrap.dedent(r"""
    import gc, os, sys
    from fmpy import extract, read_model_description
    from fmpy.simulation import instantiate_fmu
    fmu, n = sys.argv[1], int(sys.argv[2])
    md = read_model_description(fmu)
    folder = extract(fmu)
    def cycle():   # load the binary, instantiate, free the instance, unload the binary
        slave = instantiate_fmu(folder, md)
        slave.freeInstance()
    def resident():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    for _ in range(200):   # fmpy's own allocations (ctypes) settle first
        cycle()
    gc.collect()
    before = resident()
    for _ in range(n):
        cycle()
    gc.collect()
    print(resident() - before)
""")


@pytest.mark.parametrize("which", [
    "standalone",
    # pythonfmu's own binary keeps ~60 KB per load cycle (measured: 122 MB over 2,000): the
    # cost of dropping the project's binary (README, "Which FMU where"); sweeps run the
    # standalone FMU
    pytest.param("pythonfmu", marks=pytest.mark.xfail(strict=True, reason="pythonfmu's binary leaks per load"))])
def test_2000_loads_grow_memory_by_less_than_1_mb(which, standalone_fmu, crane_fmu):
    """A parameter sweep loads the FMU again for every run: 2,000 load/instantiate/free
    cycles in one process (fmpy) grow its resident memory by less than 1 MB."""
    fmu = standalone_fmu if which == "standalone" else crane_fmu
    done = subprocess.run([sys.executable, "-c", CYCLES, str(fmu), "2000"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    growth = int(done.stdout.split()[-1])
    print(f"{which}: {growth / 1024:.0f} KB over 2000 cycles")
    assert growth < 1 << 20, f"{which}: {growth / 1024:.0f} KB over 2000 load cycles"
