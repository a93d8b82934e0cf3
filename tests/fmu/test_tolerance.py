"""The importer's tolerance is the integrator's relative tolerance, in every crane FMU.

``fmi2SetupExperiment`` / ``fmi3EnterInitializationMode`` with ``toleranceDefined`` set the
core's relative tolerance (crane_set_relative_tolerance: the absolute tolerance scaled
with it) within [CRANE_RTOL_MIN, CRANE_RTOL_MAX] = [1e-12, 1e-3]; outside it the FMU warns
and integrates with the clamped value; a tolerance that is not a positive number is an
error; without toleranceDefined the core's default (1e-7) holds. Checked on the standalone
FMUs (FMI 2.0, 3.0) and the pythonfmu FMU (pythonfmu passes the tolerance to the slave's
setup_experiment; it reports the clamping as a logged warning, its call returns OK).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.simulation import apply_start_values, instantiate_fmu

import crane
from support.fmi import LOG, fmi3_logger, logged, route_fmi2_log

IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]
DT = 0.01
FMUS = ("standalone_fmu", "fmi3_fmu", "crane_fmu")
WARNING, ERROR = 1, 3
# pythonfmu's binary reports an exception of the slave as fmi2Fatal (the slave has logged
# the message at status error before)
PYTHONFMU_FAILURE = 4


@pytest.fixture(autouse=True)
def fmi2_log():
    route_fmi2_log()


@pytest.fixture(scope="module")
def unzipped(request, tmp_path_factory):
    cache = {}

    def get(which):
        if which not in cache:
            fmu = request.getfixturevalue(which)
            md = read_model_description(str(fmu))
            cache[which] = (md, extract(str(fmu), str(tmp_path_factory.mktemp(which))))
        return cache[which]
    return get


# a crane whose steps the tolerance limits (not the 10-ms grid, nor stability, as on the
# baseline): more modes, swinging from the start
CRANE = {"girder.modes": 3, "rope.modes": 2, "init.thetaY1": 0.03}


def start(md, folder, tolerance, method=1):
    """An instance of CRANE with this solver.method (the automatic choice would take the
    stiff one for its axial rope modes), initialized with this tolerance (None:
    toleranceDefined false)."""
    fmi3 = md.fmiVersion.startswith("3")
    slave = instantiate_fmu(folder, md, debug_logging=True, logger=fmi3_logger if fmi3 else None)
    if fmi3:
        assert apply_start_values(slave, md, {**CRANE, "solver.method": method}) == {}
        slave.enterInitializationMode(tolerance=tolerance, startTime=0.0)
    else:
        slave.setupExperiment(tolerance=tolerance, startTime=0.0)
        slave.enterInitializationMode()
        assert apply_start_values(slave, md, {**CRANE, "solver.method": method}) == {}
    slave.exitInitializationMode()
    return slave, fmi3


def run(md, folder, tolerance, seconds=5.0, method=1) -> np.ndarray:
    """Every output every DT of CRANE over a move of the girder and the trolleys (both
    ways)."""
    slave, fmi3 = start(md, folder, tolerance, method)
    put, get = (slave.setFloat64, slave.getFloat64) if fmi3 else (slave.setReal, slave.getReal)
    rows = []
    for k in range(int(round(seconds / DT))):
        put(IN_VR, [0.02 if k < 200 else -0.02, 0.05 if k < 100 else -0.05, -0.03])
        slave.doStep(k * DT, DT)
        rows.append(get(OUT_VR))
    slave.terminate()
    slave.freeInstance()
    return np.array(rows)


def error(result, reference) -> float:
    return float(np.max(np.abs(result - reference) / np.maximum(1.0, np.max(np.abs(reference), axis=0))))


@pytest.mark.parametrize("which", FMUS)
@pytest.mark.parametrize("method, gain", [(1, 100), (2, 30)])
def test_the_importers_tolerance_sets_the_integrators(which, method, gain, unzipped):
    """Against a run at the tightest tolerance (1e-12), a tolerance of 1e-10 is more accurate
    than the default (1e-7) by the factor gain, and 1e-4 less accurate; the FMU says what it
    integrates with. Measured: the explicit method (1) gains more than 100x, the stiff one
    (2) 76x (an order-5 method whose step control rests on an embedded order-3 estimate)."""
    md, folder = unzipped(which)
    LOG.clear()
    reference = run(md, folder, 1e-12, method=method)
    tight = run(md, folder, 1e-10, method=method)
    assert "relative tolerance 1e-10" in logged(), logged()
    default = run(md, folder, None, method=method)
    loose = run(md, folder, 1e-4, method=method)
    e_tight, e_default, e_loose = (error(r, reference) for r in (tight, default, loose))
    assert e_tight < e_default / gain and e_default < e_loose, (e_tight, e_default, e_loose)
    assert e_default > 0


@pytest.mark.parametrize("which", FMUS)
@pytest.mark.parametrize("given, used", [(1e-15, 1e-12), (0.5, 1e-3)])
def test_a_tolerance_outside_the_range_is_clamped_with_a_warning(which, given, used, unzipped):
    """1e-15 runs at 1e-12 and 0.5 at 1e-3, bit for bit, with a warning naming the given
    tolerance, the range and the value used."""
    md, folder = unzipped(which)
    LOG.clear()
    clamped = run(md, folder, given, seconds=1.0)
    warnings = logged(WARNING)
    for words in ("tolerance", repr(given), "[1e-12, 0.001]", f"integrating with {used!r}"):
        assert words in warnings, (words, logged())
    np.testing.assert_array_equal(clamped, run(md, folder, used, seconds=1.0))


@pytest.mark.parametrize("which", FMUS)
@pytest.mark.parametrize("bad", [0.0, -1e-6, math.nan, math.inf])
def test_a_tolerance_that_is_not_a_positive_number_is_an_error(which, bad, unzipped):
    md, folder = unzipped(which)
    fmi3 = md.fmiVersion.startswith("3")
    # pythonfmu passes messages on only with debug logging on
    slave = instantiate_fmu(folder, md, debug_logging=True, logger=fmi3_logger if fmi3 else None)
    LOG.clear()
    with pytest.raises(FMICallException) as info:
        if fmi3:
            slave.enterInitializationMode(tolerance=bad, startTime=0.0)
        else:
            slave.setupExperiment(tolerance=bad, startTime=0.0)
    assert info.value.status == (PYTHONFMU_FAILURE if which == "crane_fmu" else ERROR)
    assert "tolerance" in logged(ERROR) and "not a positive number" in logged(ERROR), logged()
    slave.freeInstance()


def test_a_restored_state_keeps_its_tolerance(unzipped):
    """A state of an instance at tolerance 1e-10, deserialized into one at the default,
    continues as the first: the tolerance is part of the state."""
    md, folder = unzipped("standalone_fmu")
    a, _ = start(md, folder, 1e-10)
    b, _ = start(md, folder, None)
    for k in range(50):
        a.setReal(IN_VR, [0.02, 0.05, -0.03])
        a.doStep(k * DT, DT)
    data = a.serializeFMUstate(a.getFMUstate())
    b.setFMUstate(b.deSerializeFMUstate(data))
    for k in range(50, 150):
        for s in (a, b):
            s.setReal(IN_VR, [-0.02, -0.05, 0.03])
            s.doStep(k * DT, DT)
        np.testing.assert_array_equal(b.getReal(OUT_VR), a.getReal(OUT_VR))
    for s in (a, b):
        s.terminate()
        s.freeInstance()
