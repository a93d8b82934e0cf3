"""Fuzz: 100 random parameter sets through the standalone FMU in fmpy (30 of them also
through the pythonfmu FMU), each in its own process with a timeout. Each set changes one to
four parameters of the baseline crane, drawn log-uniformly across and beyond their declared
ranges (a tenth of the lower bound to ten times the upper; linearly for signed ones), and
runs 2 s at 10-ms steps under random moderate drives. Every run must finish with finite
outputs at every step, or fail with a message logged at status error and the FMU's failure
status (the standalone FMU fmi2Error; the pythonfmu FMU fmi2Fatal, which is how pythonfmu's
binary reports any exception of the slave); none may crash, hang (60 s) or report a
non-finite output with status OK.
"""
import math
import multiprocessing
import random

import pytest
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException

import crane
from support.fmi import route_fmi2_log

SETS, SEED, T_END, DT, TIMEOUT = 100, 20261215, 2.0, 0.01, 60.0
FMI2_ERROR, FMI2_FATAL = 3, 4
IN_VR = [i.vr for i in crane.INPUTS]
OUT_VR = [o.vr for o in crane.OUTPUTS]


def draw(spec, rng):
    """A value of one parameter across and beyond its declared range."""
    if spec.kind == "Boolean":
        return rng.random() < 0.5
    if spec.kind == "Integer":
        return rng.randint(int(spec.min), int(spec.max) + 2)
    lo = spec.min if spec.min is not None else -1e3
    hi = spec.max if spec.max is not None else 1e3
    if lo > 0:
        return math.exp(rng.uniform(math.log(lo / 10), math.log(hi * 10)))
    return rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo))


def parameter_sets():
    rng = random.Random(SEED)
    specs = [s for s in crane.PARAMETERS if s.name != "solver.maxSteps"]
    sets = []
    for _ in range(SETS):
        chosen = rng.sample(specs, rng.randint(1, 4))
        values = {s.name: draw(s, rng) for s in chosen}
        drives = [(rng.uniform(-0.3, 0.3), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05))
                  for _ in range(int(T_END / 0.1))]
        sets.append((values, drives))
    return sets


def run_one(unzipped, md, values, drives, failure_status, conn):
    """In a child process: instantiate, initialize with values, step; report the outcome."""
    log = []
    route_fmi2_log(log)
    by_name = {v.name: v for v in md.modelVariables}
    slave = instantiate_fmu(unzipped, md, debug_logging=True)
    steps = 0
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        for name, value in values.items():
            vr = [by_name[name].valueReference]
            kind = by_name[name].type
            if kind == "Real":
                slave.setReal(vr, [float(value)])
            elif kind == "Integer":
                slave.setInteger(vr, [int(value)])
            else:
                slave.setBoolean(vr, [bool(value)])
        slave.exitInitializationMode()
        for k in range(int(round(T_END / DT))):
            out = slave.getReal(OUT_VR)
            if not all(math.isfinite(x) for x in out):
                conn.send(("non-finite output with status OK", k, log))
                return
            slave.setReal(IN_VR, list(drives[min(k // 10, len(drives) - 1)]))
            slave.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
            steps += 1
        conn.send(("ok", steps, log))
    except FMICallException as e:
        errors = [m for s, m in log if s == FMI2_ERROR]
        conn.send(("error" if e.status == failure_status and errors and errors[-1].strip()
                   else f"failure with status {e.status} and no message", steps, log))


@pytest.fixture(params=["standalone", "pythonfmu"])
def fmu_under_test(request, tmp_path_factory):
    """(extracted FMU, its model description, the status of a failure, how many sets)."""
    path = request.getfixturevalue("standalone_fmu" if request.param == "standalone" else "crane_fmu")
    unzipped = extract(str(path), str(tmp_path_factory.mktemp(request.param)))
    status, sets = (FMI2_ERROR, SETS) if request.param == "standalone" else (FMI2_FATAL, 30)
    return unzipped, read_model_description(str(path)), status, sets


def test_random_parameter_sets_finish_or_fail_with_a_message(fmu_under_test):
    unzipped, md, failure_status, n_sets = fmu_under_test
    ctx = multiprocessing.get_context("fork")
    outcomes = []
    for values, drives in parameter_sets()[:n_sets]:
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=run_one, args=(str(unzipped), md, values, drives, failure_status, child))
        proc.start()
        child.close()
        if parent.poll(TIMEOUT):
            result = parent.recv()
        else:
            result = ("hang", 0, [])
        proc.join(5)
        if proc.is_alive():
            proc.kill()
            proc.join()
        if proc.exitcode not in (0, None) and result[0] in ("ok", "error"):
            result = (f"exit code {proc.exitcode}", result[1], result[2])
        outcomes.append((values, result))
    bad = [(v, r[0], r[2][-1:]) for v, r in outcomes if r[0] not in ("ok", "error")]
    assert not bad, bad
    kinds = [r[0] for _, r in outcomes]
    # the draw is meant to reach both outcomes often; a test that only ever failed at
    # initialization would show nothing about running cranes
    assert kinds.count("ok") >= n_sets // 5 and kinds.count("error") >= n_sets // 5, kinds
