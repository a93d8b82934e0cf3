"""The FMU in a host process that has no Python in it.

A small C host (tests/c_host/fmi2_host.c, compiled here with gcc) loads the FMU through the
FMI 2.0 C API -- dlopen(RTLD_LOCAL), fmi2Instantiate ... fmi2DoStep ... fmi2FreeInstance --
started with a clean environment: PATH=/usr/bin:/bin and HOME only, no venv on the PATH, no
PYTHONHOME or PYTHONPATH. The FMU then starts the interpreter recorded when it was built (the
one running these tests). Its outputs must equal fmpy's, step by step, to 1e-9.

The FMU binary's error paths are checked with a probe slave (tests/c_host/ProbeSlave.py, built
here with pythonfmu and patched with fmu_binary) so that they do not depend on the model.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract

ROOT = Path(__file__).resolve().parents[1]
HOST_SRC = ROOT / "tests" / "c_host" / "fmi2_host.c"
PROBE_SRC = ROOT / "tests" / "c_host" / "ProbeSlave.py"
ENV_VAR = "CRANE_FMU_PYTHON"
MODEL = "ElasticDualTrolleyCrane"
STOP, STEP = 10.0, 0.01
INPUTS = ("girder.a", "trolley1.a", "trolley2.a")

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


# ----------------------------------------------------------------------------- helpers

def clean_env(home: Path, **extra: str) -> dict[str, str]:
    home.mkdir(parents=True, exist_ok=True)
    return {"PATH": "/usr/bin:/bin", "HOME": str(home), **extra}


def run_host(host: Path, fmu_dir: Path, home: Path, *args: str, env_extra: dict | None = None,
             timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([str(host), *args, str(fmu_dir)], env=clean_env(home, **(env_extra or {})),
                          capture_output=True, text=True, timeout=timeout)


def parse_host_output(stdout: str) -> tuple[list[str], dict[int, np.ndarray]]:
    names: list[str] = []
    rows: dict[int, list[list[float]]] = {}
    for line in stdout.splitlines():
        if line.startswith("# "):
            names = line[2:].split(",")
        elif line[:1].isdigit():
            fields = line.split(",")
            rows.setdefault(int(fields[0]), []).append([float(x) for x in fields[1:]])
    return names, {k: np.array(v) for k, v in rows.items()}


def baseline_inputs(n_steps: int, dt: float) -> np.ndarray:
    """Accelerations held over each step: trapezoid velocity profiles of the girder and of
    both trolleys together (a transfer of the cargo), corners on the step grid."""
    t = np.arange(n_steps) * dt
    a = np.zeros((n_steps, 3))
    a[:, 0] = np.where(t < 1.5, 0.2, 0.0) - np.where((t >= 4.5) & (t < 6.0), 0.2, 0.0)
    trolley = np.where(t < 2.0, 0.25, 0.0) - np.where((t >= 5.0) & (t < 7.0), 0.25, 0.0)
    a[:, 1] = trolley
    a[:, 2] = trolley
    return a


def write_inputs(path: Path, values: np.ndarray, names=INPUTS) -> Path:
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in values:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    return path


def run_fmpy(fmu: Path, workdir: Path, inputs: np.ndarray, sets: dict[str, float] | None = None,
             names=INPUTS, stop=STOP, step=STEP) -> tuple[list[str], np.ndarray]:
    """The same loop as the C host, through fmpy: outputs at every communication point."""
    from fmpy import read_model_description
    from fmpy.simulation import apply_start_values, instantiate_fmu

    md = read_model_description(str(fmu))
    unzipped = extract(fmu, workdir)
    by_name = {v.name: v for v in md.modelVariables}
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    out_vr = [v.valueReference for v in outputs]
    in_vr = [by_name[n].valueReference for n in names]
    slave = instantiate_fmu(str(unzipped), md)
    assert apply_start_values(slave, md, dict(sets or {})) == {}  # as the C host: before setup
    slave.setupExperiment(startTime=0.0, stopTime=stop)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    n_steps = int(round(stop / step))
    rows = []
    for n in range(n_steps + 1):
        rows.append(slave.getReal(out_vr))
        if n == n_steps:
            break
        slave.setReal(in_vr, [float(x) for x in inputs[min(n, len(inputs) - 1)]])
        slave.doStep(n * step, step)
    slave.terminate()
    slave.freeInstance()
    return [v.name for v in outputs], np.array(rows)


# ----------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("c_host")


@pytest.fixture(scope="module")
def host(work) -> Path:
    exe = work / "fmi2_host"
    subprocess.run(["gcc", "-O2", "-Wall", "-o", str(exe), str(HOST_SRC), "-ldl"], check=True)
    return exe


@pytest.fixture(scope="module")
def crane_dir(crane_unzipped) -> Path:
    """conftest's crane_fmu (built by the script users run), extracted."""
    return crane_unzipped


@pytest.fixture(scope="module")
def baseline(work):
    values = baseline_inputs(int(round(STOP / STEP)), STEP)
    return values, write_inputs(work / "baseline_inputs.csv", values)


@pytest.fixture(scope="module")
def probe_fmu(work) -> Path:
    import fmu_binary

    src = work / "probe_src"
    src.mkdir()
    shutil.copy2(PROBE_SRC, src / PROBE_SRC.name)
    out = work / "probe"
    # in a child process: pythonfmu's builder imports the slave module
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(src / PROBE_SRC.name),
                    "-d", str(out)], check=True, capture_output=True)
    fmu = out / "ProbeSlave.fmu"
    fmu_binary.patch_fmu(fmu)
    return fmu


@pytest.fixture(scope="module")
def probe_dir(work, probe_fmu) -> Path:
    return extract(probe_fmu, work / "probe_unzipped")


# ----------------------------------------------------------------------------- the model in a C host

def test_fmu_records_the_interpreter_that_built_it(crane_fmu):
    with zipfile.ZipFile(crane_fmu) as z:
        assert "resources/python_interpreter.txt" in z.namelist()


def test_binary_does_not_link_libpython(crane_dir):
    so = crane_dir / "binaries" / "linux64" / f"{MODEL}.so"
    nm = subprocess.run(["nm", "-D", "--undefined-only", str(so)], capture_output=True, text=True)
    if nm.returncode == 0:
        assert "Py" not in nm.stdout, "the FMU binary must not need Python symbols at load time"


@pytest.fixture(scope="module")
def fmpy_baseline(crane_fmu, baseline, work):
    return run_fmpy(crane_fmu, work / "fmpy_baseline", baseline[0])


def test_c_host_baseline_equals_fmpy(host, crane_dir, baseline, fmpy_baseline, work):
    values, csv = baseline
    proc = run_host(host, crane_dir, work / "home", "--stop", str(STOP), "--step", str(STEP),
                    "--inputs", str(csv))
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    names, rows = parse_host_output(proc.stdout)
    c = rows[1]
    assert c.shape[0] == int(round(STOP / STEP)) + 1
    assert np.all(np.isfinite(c))

    fmpy_names, f = fmpy_baseline
    assert names == fmpy_names
    assert np.array_equal(c[:, 0], np.arange(c.shape[0]) * STEP)
    diff = np.max(np.abs(c[:, 1:] - f))
    print(f"C host vs fmpy, baseline {STOP:g} s at {STEP:g} s: max |difference| = {diff:.3g}")
    assert diff <= 1e-9
    # the run is not trivial: the trolleys moved and the ropes swung
    x1 = f[:, names.index("trolley1.x")]
    assert x1[-1] - x1[0] > 1.0
    assert np.max(np.abs(f[:, names.index("rope1.thetaX")])) > 1e-4


def test_c_host_two_interleaved_instances_are_independent(host, crane_fmu, crane_dir, baseline, work):
    values, csv = baseline
    heavier = {"cargo.m": 1.5 * _start_value(crane_fmu, "cargo.m")}
    stop = 5.0
    proc = run_host(host, crane_dir, work / "home", "--stop", str(stop), "--step", str(STEP),
                    "--inputs", str(csv), "--instances", "2",
                    *[a for k, v in heavier.items() for a in ("--set2", f"{k}={v!r}")])
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    _, rows = parse_host_output(proc.stdout)
    _, f1 = run_fmpy(crane_fmu, work / "fmpy_i1", values, stop=stop)
    _, f2 = run_fmpy(crane_fmu, work / "fmpy_i2", values, sets=heavier, stop=stop)
    assert np.max(np.abs(rows[1][:, 1:] - f1)) <= 1e-9
    assert np.max(np.abs(rows[2][:, 1:] - f2)) <= 1e-9
    assert np.max(np.abs(f1 - f2)) > 1e-6  # the two instances really differ


def test_c_host_misuse_in_step_mode_fails_and_changes_nothing(host, crane_dir, baseline, fmpy_baseline, work):
    """fmi2SetReal/fmi2GetReal calls that the binary's fast path must not serve (a parameter,
    an output, a variable that is not Real, an unknown value reference after a valid one) go
    to the slave: fmi2Error with its message naming the variable, and the run then equals
    fmpy's."""
    values, csv = baseline
    proc = run_host(host, crane_dir, work / "home", "--stop", str(STOP), "--step", str(STEP),
                    "--inputs", str(csv), "--misuse")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    for what in ("set_parameter", "set_output", "set_wrong_type", "get_unknown", "get_wrong_type"):
        assert f"MISUSE {what} fmi2Error" in proc.stdout, proc.stdout[:2000]
    log = proc.stderr
    assert "fmi2SetReal: ElasticDualTrolleyCrane.FmuError: parameter girder.L is fixed" in log
    assert "girder.y is an output and cannot be set" in log
    assert log.count("variable girder.modes (value reference 4) is Integer, not Real") == 2
    assert "fmi2GetReal: ElasticDualTrolleyCrane.FmuError: no variable has value reference 1000000" in log
    _, rows = parse_host_output(proc.stdout)
    assert np.max(np.abs(rows[1][:, 1:] - fmpy_baseline[1])) <= 1e-9


def test_glue_checks_the_fast_path_buffers():
    """glue.fast_access: None for a slave without one; the addresses of a slave's buffers; a
    TypeError (so fmi2Instantiate fails with a message) for buffers the C side cannot use."""
    import ctypes

    glue: dict = {}
    exec((ROOT / "fmu_binary" / "src" / "glue.py").read_text(), glue)

    class Slave:
        def __init__(self, values, access):
            self._fast_access = lambda: (values, access)

    assert glue["fast_access"](object()) is None
    values, access = np.arange(4.0), np.array([1, 3, 0, 1], dtype=np.uint8)
    va, aa, n, keep = glue["fast_access"](Slave(values, access))
    assert (va, aa, n) == (values.ctypes.data, access.ctypes.data, 4)
    assert ctypes.c_double.from_address(va + 8).value == 1.0
    readonly = np.arange(4.0)
    readonly.flags.writeable = False
    for bad in [(values.astype(np.float32), access), (values, access.astype(np.int16)),
                (values[::2], access[:2]), (values, access[:3]), (readonly, access)]:
        with pytest.raises(TypeError, match="_fast_access"):
            glue["fast_access"](Slave(*bad))


def test_libcosim_c_library_host_equals_fmpy(crane_fmu, crane_dir, baseline, fmpy_baseline, work):
    """libcosim's C library (from the libcosimpy wheel) driven from C: two instances, the
    engine's worker threads calling the FMU, no Python in the process."""
    libcosimpy = pytest.importorskip("libcosimpy")
    libdir = Path(libcosimpy.__file__).parent / "libcosimc"
    if not (libdir / "libcosimc.so").is_file():
        pytest.skip("libcosimpy has no libcosimc.so")
    exe = work / "cosim_host"
    subprocess.run(["gcc", "-O2", "-Wall", "-o", str(exe), str(HOST_SRC.parent / "cosim_host.c"),
                    f"-L{libdir}", "-lcosimc", f"-Wl,-rpath,{libdir}"], check=True)
    values, csv = baseline
    proc = subprocess.run([str(exe), "--stop", str(STOP), "--step", str(STEP), "--inputs", str(csv),
                           "--instances", "2", str(crane_fmu), str(crane_dir)],
                          env=clean_env(work / "home"), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    names, rows = parse_host_output(proc.stdout)
    fmpy_names, f = fmpy_baseline
    assert names == fmpy_names
    for k in (1, 2):  # libcosim observes after each step: from t = STEP on
        assert rows[k].shape == (f.shape[0] - 1, f.shape[1] + 1)
        assert np.allclose(rows[k][:, 0], np.arange(1, f.shape[0]) * STEP, rtol=0, atol=1e-12)
        diff = np.max(np.abs(rows[k][:, 1:] - f[1:]))
        print(f"libcosim C host instance {k} vs fmpy: max |difference| = {diff:.3g}")
        assert diff <= 1e-9


def _start_value(fmu: Path, name: str) -> float:
    from fmpy import read_model_description

    v = {v.name: v for v in read_model_description(str(fmu)).modelVariables}[name]
    return float(v.start)


# ----------------------------------------------------------------------------- finding the interpreter

def test_override_variable_selects_the_interpreter(host, probe_dir, work):
    proc = run_host(host, probe_dir, work / "home", "--stop", "0.05",
                    env_extra={ENV_VAR: sys.executable})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "DONE" in proc.stdout


def test_missing_interpreter_fails_at_instantiate_with_a_message(host, probe_dir, work):
    proc = run_host(host, probe_dir, work / "home", "--stop", "0.05",
                    env_extra={ENV_VAR: "/nonexistent/bin/python3"})
    assert proc.returncode == 3, proc.stdout + proc.stderr  # not a crash (negative) nor a hang
    assert "INSTANTIATE_FAILED" in proc.stdout
    log = proc.stderr
    assert "LOG inst1 fmi2Error" in log
    assert f"{ENV_VAR}=/nonexistent/bin/python3" in log
    assert "cannot run" in log
    assert "Fix:" in log and ENV_VAR in log


def test_missing_record_fails_at_instantiate_with_a_message(host, probe_fmu, work):
    d = extract(probe_fmu, work / "probe_no_record")
    (d / "resources" / "python_interpreter.txt").unlink()
    proc = run_host(host, d, work / "home", "--stop", "0.05")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "python_interpreter.txt" in proc.stderr and ENV_VAR in proc.stderr


def test_recorded_interpreter_gone_fails_with_a_message(host, probe_fmu, work):
    d = extract(probe_fmu, work / "probe_bad_record")
    rec = d / "resources" / "python_interpreter.txt"
    text = rec.read_text().replace("executable=", "executable=/nonexistent")
    rec.write_text(text)
    proc = run_host(host, d, work / "home", "--stop", "0.05")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "does not exist" in proc.stderr and ENV_VAR in proc.stderr


@pytest.mark.skipif(not Path("/usr/bin/python3").exists(), reason="needs the system python3")
def test_interpreter_without_the_packages_reports_the_missing_module(host, probe_dir, work):
    probe = subprocess.run(["/usr/bin/python3", "-c", "import numpy"], capture_output=True)
    if probe.returncode == 0:
        pytest.skip("the system python3 has numpy")
    proc = run_host(host, probe_dir, work / "home", "--stop", "0.05",
                    env_extra={ENV_VAR: "/usr/bin/python3"})
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "ModuleNotFoundError: No module named 'numpy'" in proc.stderr
    assert ENV_VAR in proc.stderr


def test_libpython_linked_from_the_static_library(host, work):
    """For interpreters built without --enable-shared: patch_fmu links a shared libpython from
    the static one into the FMU (forced here: this interpreter has both)."""
    import fmu_binary

    fields = fmu_binary._fields(fmu_binary.interpreter_record())
    if not fields.get("static"):
        pytest.skip("this interpreter has no static libpython")
    src = work / "probe_static_src"
    src.mkdir()
    shutil.copy2(PROBE_SRC, src / PROBE_SRC.name)
    out = work / "probe_static"
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(src / PROBE_SRC.name),
                    "-d", str(out)], check=True, capture_output=True)
    fmu = out / "ProbeSlave.fmu"
    fmu_binary.patch_fmu(fmu, static_libpython=True)
    d = extract(fmu, work / "probe_static_unzipped")
    record = (d / "resources" / "python_interpreter.txt").read_text()
    assert "libpython=fmu:binaries/linux64/" in record
    csv = write_inputs(work / "probe_static_inputs.csv", np.ones((1, 1)), names=("u",))
    proc = run_host(host, d, work / "home", "--stop", "0.05", "--inputs", str(csv))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _, rows = parse_host_output(proc.stdout)
    assert rows[1][-1, 1] > 0  # numpy ran


# ----------------------------------------------------------------------------- exceptions

def test_exception_is_fmi2Error_and_other_instance_goes_on(host, probe_dir, work):
    csv = write_inputs(work / "probe_inputs.csv", np.ones((1, 1)), names=("u",))
    proc = run_host(host, probe_dir, work / "home", "--stop", "0.1", "--instances", "2",
                    "--inputs", str(csv), "--set", "fail_at=0.03", "--tolerate-errors")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "STEP_STATUS 1 0.029999999999999999 fmi2Error" in proc.stdout
    assert "RESET_STATUS 1 fmi2OK" in proc.stdout
    assert "LOG inst1 fmi2Warning logStatusWarning: about to fail" in proc.stderr
    assert "LOG inst1 fmi2Error logStatusError: fmi2DoStep: ValueError: probe failure at t=0.03" in proc.stderr
    _, rows = parse_host_output(proc.stdout)
    assert rows[2].shape[0] == 11 and rows[1].shape[0] == 4  # instance 2 ran to the end
    assert "DONE" in proc.stdout  # fmi2FreeInstance of the failed instance returned


def test_exception_is_fmi2Error_in_fmpy(probe_fmu, work):
    """In a Python host too: fmi2Error (fmpy raises with status 3), the message reaches the
    logger with status fmi2Error, and fmi2Reset brings the instance back."""
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    from fmi_support import route_fmi2_log

    md = read_model_description(str(probe_fmu))
    d = extract(probe_fmu, work / "probe_fmpy")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = route_fmi2_log([])

    s = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier="ProbeSlave", instanceName="p")
    s.instantiate()
    s.setReal([vr["fail_at"]], [0.01])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    with pytest.raises(FMICallException) as exc:
        s.doStep(0.01, 0.01)
    assert exc.value.status == 3  # fmi2Error, not fmi2Fatal
    assert (1, "about to fail") in messages
    assert any(st == 3 and "fmi2DoStep: ValueError: probe failure at t=0.01" in m for st, m in messages), messages
    s.reset()
    s.setReal([vr["fail_at"]], [-1.0])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    s.doStep(0.01, 0.01)
    s.terminate()
    s.freeInstance()
