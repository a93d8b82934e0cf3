"""The variable reference page, generated from the tables the FMUs are built from.

``markdown()`` writes one table per FMU from the same rows the modelDescription generator
(``crane_build.description``) writes ``modelDescription.xml`` from; ``cells`` formats one
variable, so that a test can format a built modelDescription's variables the same way and
compare the page with it (``tests/docs/test_docs.py``). Run as a script it prints the page.
"""
from __future__ import annotations

import math

COLUMNS = ("name", "value reference", "causality", "type", "unit", "display unit", "min",
           "max", "start", "description")
CRANE_FMUS = ("ElasticDualTrolleyCrane.fmu (pythonfmu)", "standalone/ElasticDualTrolleyCrane.fmu",
              "standalone/ElasticDualTrolleyCrane-fmi3.fmu")


def _number(x, kind: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return ""
    if kind == "Boolean":
        return "true" if x else "false"
    if kind == "Integer":
        return str(int(x))
    return f"{float(x):.12g}"


def cells(name, vr, causality, kind, unit, display_unit, lo, hi, start, description) -> tuple:
    """One row of the page, every cell a string (the same whichever source it comes from)."""
    return (f"`{name}`", str(vr), causality, kind, unit or "", display_unit or "",
            _number(lo, kind), _number(hi, kind), _number(start, kind),
            " ".join(description.split()).replace("|", "\\|"))


def fmu_variables() -> dict:
    """"crane" and "controller" -> the FMU's variables (``crane.variables.Variable`` rows, as
    the modelDescription generator checks them), by value reference."""
    import crane
    from crane.control import VARIABLES
    from crane_build.description import checked, crane_variables

    return {"crane": crane_variables(crane), "controller": checked(VARIABLES)}


def rows(variables) -> list[tuple]:
    from crane_build.description import DISPLAY_UNITS

    out = []
    for v in variables:
        display = DISPLAY_UNITS[v.unit][0] if v.kind == "Real" and v.unit in DISPLAY_UNITS else ""
        start = None if v.initial == "calculated" else v.start
        out.append(cells(v.name, v.vr, v.causality, v.kind, v.unit if v.kind == "Real" else "",
                         display, v.min, v.max, start, v.description))
    return out


def table(variables) -> list[str]:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows(variables)]


def markdown() -> str:
    from crane_build.description import FMI3_TIME_VR

    fmus = fmu_variables()
    lines = [
        "# Variables", "",
        "Generated at build time from the tables the FMUs are built from (`crane.variables`: "
        "`PARAMETERS`, `INPUTS`, `OUTPUTS`; `crane.control.VARIABLES`); a test compares this page "
        "with the modelDescription.xml of every built FMU. Units are SI; angles are declared "
        "in `rad` with the display unit `deg`. Parameters are `fixed` (set them before "
        "initialization), inputs and outputs `continuous`; an output has no start value (its "
        "initial value is calculated from the parameters). `min` and `max` are the ranges the "
        "model enforces: a value outside fails initialization with a message naming the "
        "variable.", "",
        "## The crane FMUs", "",
        "The three crane FMUs (" + ", ".join(f"`{f}`" for f in CRANE_FMUS) + ") have these "
        "variables, with the same names and value references. In FMI 3.0 the types are "
        "`Float64` (Real), `Int32` (Integer) and `Boolean`, and the FMU has the independent "
        f"variable `time` (value reference {FMI3_TIME_VR}) besides.", "",
        *table(fmus["crane"]), "",
        "## The controller FMU", "",
        "`standalone/AntiSwayController.fmu` and `standalone/AntiSwayController-fmi3.fmu` "
        "(the controller in C): its inputs carry the names of the crane outputs they are "
        "connected to, its outputs those of the crane inputs; `design.*` is the crane model "
        "the controller is designed on (the rigid crane, N = M = 0, by default).", "",
        *table(fmus["controller"]), ""]
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown())
