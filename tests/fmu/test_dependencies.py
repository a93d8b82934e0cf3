"""Output dependencies: declared in every FMU's ModelStructure and true of how it behaves.

The generator (fmu_build.description: output_dependencies, initial_dependencies) declares,
for every FMU of the project, ``dependencies=""`` on each output (no output depends on an
input at the same instant: the FMUs have no direct feedthrough in co-simulation) and, on
each initial unknown, the parameters (never an input). Here: the built modelDescriptions
say exactly that, by index (FMI 2.0) or value reference (FMI 3.0), against the variable
tables; fmpy validates them; and each FMU behaves so: setting its inputs without a step,
in initialization mode and in step mode, changes none of its outputs.
"""
from __future__ import annotations

import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.simulation import instantiate_fmu
from fmpy.validation import validate_fmu

import crane
from crane import control

FMUS = ("crane_fmu", "standalone_fmu", "fmi3_fmu", "controller_fmu")


def declared_table(which):
    """(parameter value references, input names, output names) of the FMU's table."""
    if which == "controller_fmu":
        rows = control.VARIABLES
        return ([v.vr for v in rows if v.causality == "parameter"],
                [v.name for v in rows if v.causality == "input"],
                [v.name for v in rows if v.causality == "output"])
    return [s.vr for s in crane.PARAMETERS], [i.name for i in crane.INPUTS], list(crane.OUTPUT_NAMES)


def structure(fmu):
    """(fmi version, variables in ModelVariables order as (name, vr, causality), the
    ModelStructure's outputs and initial unknowns as {vr: dependencies attribute or None})."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    version = root.get("fmiVersion")
    variables = [(v.get("name"), int(v.get("valueReference")), v.get("causality"))
                 for v in root.find("ModelVariables")]
    ms = root.find("ModelStructure")
    if version.startswith("2"):
        by_index = {i: vr for i, (_, vr, _) in enumerate(variables, start=1)}
        deps = lambda u: (None if u.get("dependencies") is None
                          else sorted(by_index[int(i)] for i in u.get("dependencies").split()))
        outputs = {by_index[int(u.get("index"))]: deps(u) for u in ms.find("Outputs")}
        initial = {by_index[int(u.get("index"))]: deps(u) for u in ms.find("InitialUnknowns")}
    else:
        deps = lambda u: (None if u.get("dependencies") is None
                          else sorted(int(r) for r in u.get("dependencies").split()))
        outputs = {int(u.get("valueReference")): deps(u) for u in ms.findall("Output")}
        initial = {int(u.get("valueReference")): deps(u) for u in ms.findall("InitialUnknown")}
    return version, variables, outputs, initial


@pytest.mark.parametrize("which", FMUS)
def test_model_structure_declares_the_dependencies_of_the_tables(which, request):
    """Every output of the table is in Outputs with dependencies="" and in InitialUnknowns
    with the table's parameters as its dependencies (and nothing else there); the FMU
    validates clean in fmpy."""
    fmu = request.getfixturevalue(which)
    assert validate_fmu(str(fmu)) == []
    version, variables, outputs, initial = structure(fmu)
    parameters, _, output_names = declared_table(which)
    vr_of = {name: vr for name, vr, _ in variables}
    expected = {vr_of[n] for n in output_names}
    assert set(outputs) == expected and set(initial) == expected
    for vr in expected:
        assert outputs[vr] == [], (which, vr, outputs[vr])
        assert initial[vr] == sorted(parameters), (which, vr, initial[vr])
    assert all(c == "parameter" for _, vr, c in variables if vr in parameters)


class Fmu:
    """One instance of an FMU in fmpy, Real/Float64 access by name, FMI 2.0 or 3.0."""

    def __init__(self, fmu, tmp):
        self.md = read_model_description(str(fmu))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.slave = instantiate_fmu(extract(str(fmu), str(tmp)), self.md)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        if self.fmi3:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        return np.array(self.slave.getFloat64(vrs) if self.fmi3 else self.slave.getReal(vrs))

    def set(self, names, values):
        vrs = [self.vr[n] for n in names]
        (self.slave.setFloat64 if self.fmi3 else self.slave.setReal)(vrs, [float(x) for x in values])


@pytest.mark.parametrize("which", FMUS)
def test_setting_inputs_without_a_step_changes_no_output(which, request, tmp_path):
    """In initialization mode and in step mode (after steps that moved the crane or the
    controller), inputs set to other values, twice, leave every output bit for bit as it
    was; the next step then uses them (an output changes: the inputs did arrive)."""
    fmu = Fmu(request.getfixturevalue(which), tmp_path)
    rng = np.random.default_rng(18)
    scale = 0.05 if which != "controller_fmu" else 0.5   # accelerations (m/s2); measurements
    before = fmu.get(fmu.outputs)
    for _ in range(2):
        fmu.set(fmu.inputs, rng.uniform(-scale, scale, len(fmu.inputs)))
        np.testing.assert_array_equal(fmu.get(fmu.outputs), before)
    fmu.slave.exitInitializationMode()
    t, h = 0.0, 0.01
    for _ in range(20):
        fmu.set(fmu.inputs, rng.uniform(-scale, scale, len(fmu.inputs)))
        fmu.slave.doStep(t, h)
        t += h
    before = fmu.get(fmu.outputs)
    for _ in range(3):
        fmu.set(fmu.inputs, rng.uniform(-scale, scale, len(fmu.inputs)))
        np.testing.assert_array_equal(fmu.get(fmu.outputs), before)
    fmu.slave.doStep(t, h)
    assert not np.array_equal(fmu.get(fmu.outputs), before)
    fmu.slave.terminate()
    fmu.slave.freeInstance()
