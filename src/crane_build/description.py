"""modelDescription.xml of every crane FMU, FMI 2.0 and FMI 3.0, from one declaration.

The declaration is the variable tables (``crane.variables``: rows of
:class:`crane.variables.Variable` with names, value references, types, units, ranges, start
values, descriptions); :func:`fmi2` and :func:`fmi3` write the whole modelDescription from
those rows: units with
their SI base units (``deg`` as the display unit of angles), ``min``/``max`` where the model
enforces a range, start values, ``ModelStructure`` (outputs and initial unknowns, with
their ``dependencies``: see :func:`output_dependencies`). What
differs between the FMUs (the interface element's capabilities, identifiers, log
categories) is passed in by the builder.
"""
from __future__ import annotations

import math
import re
from xml.etree import ElementTree as ET

from crane.variables import Variable

# SI base units of <BaseUnit>, and the derived units the tables may use.
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
DERIVED_UNITS = {
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1},
    "1": {},
}
# Display units: unit -> (display unit, factor, offset); display = factor * value + offset.
DISPLAY_UNITS = {"rad": ("deg", 180.0 / math.pi, 0.0)}

# FMI 3 type of each of the tables' kinds (the mode counts are Int32, as FMI 2's Integer).
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
# FMI 3 requires the independent variable, time, among the variables; its value reference
# lies far from the tables' (which count up from 0), so that they can grow.
FMI3_TIME_VR = 100000


class DescriptionError(ValueError):
    """The declaration cannot be written as a modelDescription (the message says why)."""


def crane_variables(crane_module) -> list[Variable]:
    """The FMU variables of the model package ``crane_module`` (the ``crane`` package),
    ordered by value reference, checked: unique value references, every one described."""
    return checked(crane_module.variables.CRANE)


def checked(variables) -> list[Variable]:
    """The rows, ordered by value reference; DescriptionError if two share one or a row has
    no description."""
    rows = sorted(variables, key=lambda v: v.vr)
    vrs = [v.vr for v in rows]
    if len(set(vrs)) != len(vrs):
        raise DescriptionError(f"value references are not unique: {vrs}")
    for v in rows:
        if not v.description:
            raise DescriptionError(f"variable {v.name} has no description")
    return rows


# --------------------------------------------------------------------------- units

def unit_exponents(unit: str) -> dict[str, int]:
    """SI base-unit exponents of a unit string such as ``"N.m2"`` or ``"m/s2"``.

    Factors are joined by ``.`` and may carry an integer exponent (``m2``, ``s-1``); a ``/``
    puts every factor after it in the denominator. ``"1"`` is dimensionless.
    """
    exponents: dict[str, int] = {}
    sign = 1
    for token in re.split(r"([./])", unit):
        if token == "/":
            sign = -1
            continue
        if token in (".", ""):
            continue
        match = re.fullmatch(r"([A-Za-z]+|1)(-?\d+)?", token)
        if not match:
            raise DescriptionError(f"cannot parse unit {unit!r} (factor {token!r})")
        symbol, power = match.group(1), int(match.group(2) or 1)
        if symbol in BASE_UNITS:
            parts = {symbol: 1}
        elif symbol in DERIVED_UNITS:
            parts = DERIVED_UNITS[symbol]
        else:
            raise DescriptionError(f"unit {unit!r}: unknown symbol {symbol!r}; add it to "
                                   "crane_build.description.DERIVED_UNITS")
        for base, e in parts.items():
            exponents[base] = exponents.get(base, 0) + sign * power * e
    return {b: e for b, e in exponents.items() if e}


def unit_definitions(units) -> ET.Element:
    """<UnitDefinitions> of these units (the same element in FMI 2.0 and 3.0)."""
    node = ET.Element("UnitDefinitions")
    for unit in sorted(set(units)):
        u = ET.SubElement(node, "Unit", name=unit)
        exps = unit_exponents(unit)
        ET.SubElement(u, "BaseUnit", {b: str(exps[b]) for b in BASE_UNITS if b in exps})
        if unit in DISPLAY_UNITS:
            name, factor, offset = DISPLAY_UNITS[unit]
            attrib = {"name": name, "factor": repr(factor)}
            if offset:
                attrib["offset"] = repr(offset)
            ET.SubElement(u, "DisplayUnit", attrib)
    return node


# --------------------------------------------------------------------------- values

def _value(v: Variable, x) -> str:
    """x as the modelDescription writes a value of v's type."""
    if v.kind == "Boolean":
        return "true" if x else "false"
    if v.kind == "Integer":
        return str(int(x))
    return repr(float(x))


def _typed_attributes(v: Variable) -> dict[str, str]:
    """unit, displayUnit, min, max, start of v (what its type element carries)."""
    attrib = {}
    if v.kind == "Real" and v.unit:
        attrib["unit"] = v.unit
        if v.unit in DISPLAY_UNITS:
            attrib["displayUnit"] = DISPLAY_UNITS[v.unit][0]
    if v.kind != "Boolean":
        if v.min is not None and v.min > -math.inf:
            attrib["min"] = _value(v, v.min)
        if v.max is not None and v.max < math.inf:
            attrib["max"] = _value(v, v.max)
    if v.start is not None and v.initial != "calculated":   # a calculated output has none
        attrib["start"] = _value(v, v.start)
    return attrib


def _common(v: Variable) -> dict[str, str]:
    attrib = {"name": v.name, "valueReference": str(v.vr), "description": v.description,
              "causality": v.causality, "variability": v.variability}
    if v.initial:
        attrib["initial"] = v.initial
    return attrib


def _root(version: str, token_name: str, token: str, meta: dict[str, str]) -> ET.Element:
    attrib = {"fmiVersion": version, "modelName": meta["modelName"], token_name: token}
    attrib.update({k: val for k, val in meta.items() if k != "modelName"})
    attrib.setdefault("variableNamingConvention", "structured")
    return ET.Element("fmiModelDescription", attrib)


def _log_categories(categories) -> ET.Element:
    node = ET.Element("LogCategories")
    for name, description in categories:
        ET.SubElement(node, "Category", name=name, description=description)
    return node


def _finish(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def _initial_unknowns(variables):
    """Every output whose initial is calculated or approx (FMI's default for outputs): their
    values at the start time depend on the parameters."""
    return [v for v in variables if v.causality == "output" and v.initial in (None, "calculated", "approx")]


# --------------------------------------------------------------------------- dependencies

def output_dependencies(variables) -> list:
    """The knowns an output depends on in step mode: none, for every output of every FMU
    of the project (crane and controller, FMI 2.0 and 3.0, standalone and pythonfmu).

    Why: these are co-simulation FMUs without direct feedthrough. An input is held over the
    next communication step; the outputs are computed at the end of a step (doStep) from
    the state reached, or at initialization, and are only read afterwards. Setting an input
    without a step changes no output (``tests/fmu/test_dependencies.py`` checks it for
    each FMU): so ``dependencies=""`` for every output. Without the attribute an importer
    must assume each output depends on each input, and one that sorts the connection graph
    (OMSimulator) then finds an algebraic loop in the crane with its controller and
    iterates. The empty list is the same for every output, so no table restates it."""
    return []


def initial_dependencies(variables) -> list:
    """The knowns an initial unknown (an output at initialization) depends on: the
    parameters (``initial="exact"``), never the inputs. The outputs at the start time are
    those of the initial state, which the parameters determine (the crane's equilibrium, the
    controller's start values); an input acts only from the first step on. Every parameter
    is listed: a superset of the true dependencies is what FMI allows, and a smaller one
    would have to be kept in step with the model by hand."""
    return [v for v in variables if v.causality == "parameter" and v.initial == "exact"]


def _fmi2_dependencies(dependencies, index) -> dict[str, str]:
    """The attributes of an FMI 2.0 ModelStructure Unknown with these dependencies (listed
    by ModelVariables index; dependenciesKind omitted: ``dependent``, FMI's default for
    initial unknowns, and none needed when the list is empty)."""
    return {"dependencies": " ".join(str(index[d.vr]) for d in dependencies)}


def _fmi3_dependencies(dependencies) -> dict[str, str]:
    """The same for an FMI 3.0 ModelStructure element (by value reference)."""
    return {"dependencies": " ".join(str(d.vr) for d in dependencies)}


# --------------------------------------------------------------------------- FMI 2.0

def fmi2(variables, *, guid: str, meta: dict[str, str], cosimulation: dict[str, str],
         log_categories, default_experiment: dict[str, str]) -> bytes:
    """An FMI 2.0 co-simulation modelDescription.xml.

    ``meta``: root attributes (``modelName`` required; description, author, version,
    license, copyright, generationTool, ...); ``cosimulation``: the attributes of
    ``<CoSimulation>`` (``modelIdentifier`` and capabilities); ``log_categories``: (name,
    description) pairs.
    """
    root = _root("2.0", "guid", guid, meta)
    ET.SubElement(root, "CoSimulation", cosimulation)
    root.append(unit_definitions(v.unit for v in variables if v.kind == "Real" and v.unit))
    root.append(_log_categories(log_categories))
    ET.SubElement(root, "DefaultExperiment", default_experiment)
    model_variables = ET.SubElement(root, "ModelVariables")
    index = {}
    for i, v in enumerate(variables, start=1):
        sv = ET.SubElement(model_variables, "ScalarVariable", _common(v))
        ET.SubElement(sv, v.kind, _typed_attributes(v))
        index[v.vr] = i
    structure = ET.SubElement(root, "ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    for v in variables:
        if v.causality == "output":
            ET.SubElement(outputs, "Unknown", index=str(index[v.vr]),
                          **_fmi2_dependencies(output_dependencies(variables), index))
    initial = ET.SubElement(structure, "InitialUnknowns")
    for v in _initial_unknowns(variables):
        ET.SubElement(initial, "Unknown", index=str(index[v.vr]),
                      **_fmi2_dependencies(initial_dependencies(variables), index))
    return _finish(root)


# --------------------------------------------------------------------------- FMI 3.0

def fmi3(variables, *, instantiation_token: str, meta: dict[str, str],
         cosimulation: dict[str, str], log_categories,
         default_experiment: dict[str, str]) -> bytes:
    """An FMI 3.0 co-simulation modelDescription.xml (arguments as for :func:`fmi2`).

    Types: Real -> Float64, Integer -> Int32, Boolean -> Boolean; the independent variable
    ``time`` (value reference FMI3_TIME_VR) first; ModelStructure lists the outputs and
    initial unknowns by value reference.
    """
    root = _root("3.0", "instantiationToken", instantiation_token, meta)
    ET.SubElement(root, "CoSimulation", cosimulation)
    root.append(unit_definitions(["s"] + [v.unit for v in variables if v.kind == "Real" and v.unit]))
    root.append(_log_categories(log_categories))
    ET.SubElement(root, "DefaultExperiment", default_experiment)
    model_variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(model_variables, "Float64", name="time", valueReference=str(FMI3_TIME_VR),
                  description="Simulation time", causality="independent",
                  variability="continuous", unit="s")
    for v in variables:
        attrib = _common(v)
        attrib.update(_typed_attributes(v))
        ET.SubElement(model_variables, FMI3_TYPES[v.kind], attrib)
    structure = ET.SubElement(root, "ModelStructure")
    for v in variables:
        if v.causality == "output":
            ET.SubElement(structure, "Output", valueReference=str(v.vr),
                          **_fmi3_dependencies(output_dependencies(variables)))
    for v in _initial_unknowns(variables):
        ET.SubElement(structure, "InitialUnknown", valueReference=str(v.vr),
                      **_fmi3_dependencies(initial_dependencies(variables)))
    return _finish(root)
