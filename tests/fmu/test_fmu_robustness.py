"""The step budget, the range warnings and the value calls of the FMU, in fmpy and a C host.

A crane that once hung importers (rope1.l = 0.0297 m, rope.zeta = 0.98,
rope.modes = 4: its damped axial modes reach |eigenvalue| 2.6e8 1/s) with the explicit method
forced (solver.method = 1): the first doStep fails with fmi2Error within the default budget
of solver.maxSteps = 10,000 internal steps, its message names the mode, and the instance
keeps its state. With the automatic choice the same crane runs.
"""
from pathlib import Path

import numpy as np
import pytest
from fmpy import instantiate_fmu
from fmpy.fmi1 import FMICallException

import crane
from support.fmi import route_fmi2_log
from support.fmi2_host import compile_host, run_host
from support.cranes import with_strain

FMI2_WARNING, FMI2_ERROR = 1, 3
# pythonfmu's binary reports an exception of the slave as fmi2Fatal
PYTHONFMU_FAILURE = 4
IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]
ROPE_03 = {"rope1.l": 0.0297, "rope.zeta": 0.98, "rope.modes": 4}
LOG: list[tuple[int, str]] = []   # (status, message)


@pytest.fixture(autouse=True)
def fmpy_log():
    route_fmi2_log(LOG)


def initialized(md, unzipped, values):
    slave = instantiate_fmu(str(unzipped), md, debug_logging=True)
    by_name = {v.name: v for v in md.modelVariables}
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in values.items():
        v = by_name[name]
        if v.type == "Integer":
            slave.setInteger([v.valueReference], [int(value)])
        else:
            slave.setReal([v.valueReference], [float(value)])
    slave.exitInitializationMode()
    return slave


def test_range_warning_is_fmi2Warning(crane_md, crane_unzipped):
    p = with_strain(0.1)
    slave = initialized(crane_md, crane_unzipped, {"rope1.EA": p.EA1})
    warnings = [m for s, m in LOG if s == FMI2_WARNING]
    assert any("rope 1's static strain" in m and "rope1.EA" in m for m in warnings), LOG
    assert not [m for s, m in LOG if s == FMI2_ERROR]
    slave.terminate()
    slave.freeInstance()


def test_budget_fails_in_a_c_host_and_the_other_instance_goes_on(standalone_fmu, tmp_path):
    """The standalone FMU (pythonfmu's binary does not load in a C host) in the plain FMI 2.0
    host: one instance over its step budget fails with the message, the other runs on."""
    from fmpy import extract

    host = compile_host(tmp_path / "fmi2_host")
    crane_unzipped = Path(extract(str(standalone_fmu), str(tmp_path / "fmu")))
    sets = [a for name, value in {**ROPE_03, "solver.method": 1}.items()
            for a in ("--set", f"{name}={value}")]
    proc = run_host(host, crane_unzipped, tmp_path / "home", "--stop", "0.1", "--instances", "2",
                    *sets, "--tolerate-errors", timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "STEP_STATUS 1 0 fmi2Error" in proc.stdout, proc.stdout[-2000:]
    assert "rope 1 axial mode 4" in proc.stderr and "solver.maxSteps" in proc.stderr
    assert "DONE" in proc.stdout
    rows = [line for line in proc.stdout.splitlines() if line.startswith("2,")]
    assert len(rows) == 11          # instance 2, at the defaults, ran to the end


def test_girder_position_does_not_enter_the_dynamics():
    """girder.y0 shifts girder.y and cargo.y and nothing else, bit for bit."""
    from crane.profiles import Trapezoid, step_accelerations
    accel = step_accelerations(0.01, girder=Trapezoid(0.133, 0, 1, 2, 3))
    runs = [crane.simulate(crane.Parameters(Y0=y0, theta_x1=0.05, theta_x2=0.05), 3.0, 0.01, accel)
            for y0 in (0.0, 1e6)]
    for name in crane.OUTPUT_NAMES:
        if name in ("girder.y", "cargo.y"):
            np.testing.assert_allclose(runs[1][name] - 1e6, runs[0][name], rtol=0, atol=1e-9)
        else:
            assert np.array_equal(runs[0][name], runs[1][name]), name
