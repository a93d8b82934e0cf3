"""Scenario files (TOML): loading and validation.

A scenario is one of the paper's studies: a base parameter set, one parameter varied over a
few values, the drive profile, the run length and communication step, the initial state,
an optional reference run (the rigid "inelastic" crane) and the figures to draw. The format
is documented in the README ("Editing a scenario") and by the files in scenarios/.

Every error is a :class:`ScenarioError` whose message starts with the file and the key at
fault, e.g. ``case1.toml: [parameters] "rope3.EA": unknown parameter``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from crane.outputs import OUTPUT_NAMES
from crane.parameters import BY_FMI_NAME, ParameterError, Parameters
from crane.profiles import PROFILES, ProfileError

from .drives import DRIVES, Profile, drive_travel, profile_keys, profile_summary

INITIAL_ANGLES = {"thetaX1": "init.thetaX1", "thetaY1": "init.thetaY1",
                  "thetaX2": "init.thetaX2", "thetaY2": "init.thetaY2"}
INITIAL_STATES = {"equilibrium": True, "undeformed": False}
FIGURE_KINDS = {
    "trajectory": "the cargo's path seen from above: cargo.y against cargo.x",
    "timeseries": "outputs against time, one panel per output, optional zoomed panel",
    "deviation": "an output and its difference from the reference run, against time",
}
MAX_STEPS = 1_000_000


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Run:
    """One simulation of a scenario: a variant or the reference."""

    scenario: str
    id: str               # file-name safe, unique within the scenario
    label: str            # legend text, e.g. "EA = 2.8e+04 N"
    value: float | None   # the varied parameter's value (None for the reference)
    start_values: dict    # FMU parameter name -> value (only those differing from the FMU's start)
    reference: bool = False

    def parameters(self) -> Parameters:
        return Parameters.from_fmi(self.start_values)


@dataclass(frozen=True)
class Figure:
    kind: str
    file: str
    title: str
    outputs: tuple[str, ...] = ()
    zoom: tuple[float, float] | None = None
    reference: bool = True


@dataclass(frozen=True)
class Scenario:
    name: str
    path: Path
    title: str
    description: str
    duration: float
    step: float
    parameters: dict            # base FMU parameters (incl. init.*)
    vary_name: str
    vary_unit: str
    vary_description: str
    values: tuple[float, ...]
    vary_parameters: dict       # FMU name -> tuple of values, one per variant
    drive: dict                 # drive name -> Profile
    reference_label: str | None
    reference_parameters: dict
    figures: tuple[Figure, ...]
    runs: tuple[Run, ...] = field(default=())

    @property
    def variants(self) -> tuple[Run, ...]:
        return tuple(r for r in self.runs if not r.reference)

    @property
    def reference(self) -> Run | None:
        return next((r for r in self.runs if r.reference), None)

    @property
    def motion(self) -> str:
        """'girder' (girder travel), 'trolleys' (trolley traverse), 'both' or 'none'."""
        g = "girder" in self.drive
        t = "trolley1" in self.drive or "trolley2" in self.drive
        return {(True, False): "girder", (False, True): "trolleys",
                (True, True): "both"}.get((g, t), "none")


# ---------------------------------------------------------------------------------------
# helpers

def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class _Ctx:
    def __init__(self, path: Path, table: str = ""):
        self.path = path
        self.table_name = table   # the scenario is this table of another file (a sweep's [base])

    def error(self, where: str, message: str) -> ScenarioError:
        if self.table_name:   # [parameters] -> [base.parameters], top level -> [base]
            where = (f"[{self.table_name}]" if where == "top level" else
                     re.sub(r"^(\[+)", lambda m: m.group(1) + self.table_name + ".", where))
        return ScenarioError(f"{self.path.name}: {where}: {message}")

    def table(self, data: dict, key: str, where: str, required=True) -> dict | None:
        if key not in data:
            if required:
                prefix = f"{self.table_name}." if self.table_name else ""
                raise self.error(where, f"missing table [{prefix}{key}]" if not where.startswith("[")
                                 else f"missing key {key!r}")
            return None
        v = data[key]
        if not isinstance(v, dict):
            raise self.error(where, f"{key!r} must be a table, got {type(v).__name__}")
        return v

    def only(self, data: dict, allowed, where: str):
        for k in data:
            if k not in allowed:
                raise self.error(where, f"unknown key {k!r} (allowed: {', '.join(allowed)})")

    def number(self, data: dict, key: str, where: str, required=True, default=None,
               positive=False):
        if key not in data:
            if required:
                raise self.error(where, f"missing key {key!r}")
            return default
        v = data[key]
        if not _is_number(v):
            raise self.error(f"{where} {key}", f"must be a finite number, got {v!r}")
        if positive and not v > 0:
            raise self.error(f"{where} {key}", f"must be > 0, got {v!r}")
        return float(v)

    def string(self, data: dict, key: str, where: str, required=True, default=None):
        if key not in data:
            if required:
                raise self.error(where, f"missing key {key!r}")
            return default
        v = data[key]
        if not isinstance(v, str):
            raise self.error(f"{where} {key}", f"must be a string, got {v!r}")
        return v


def _check_parameter_value(ctx: _Ctx, where: str, name: str, value):
    """The value as the TOML type the parameter's kind needs (the file format); whether it
    is valid is the model's question, asked of every run's whole parameter set."""
    if name not in BY_FMI_NAME:
        close = [n for n in BY_FMI_NAME if n.split(".")[-1].lower() == name.split(".")[-1].lower()]
        hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
        raise ctx.error(f'{where} "{name}"', f"unknown parameter{hint}; the FMU's parameters "
                        f"are: {', '.join(BY_FMI_NAME)}")
    kind = BY_FMI_NAME[name].kind
    if kind == "Real" and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise ctx.error(f'{where} "{name}"', f"must be a finite number, got {value!r}")
    if kind == "Integer" and (isinstance(value, bool) or not isinstance(value, int)):
        raise ctx.error(f'{where} "{name}"', f"must be an integer, got {value!r}")
    if kind == "Boolean" and not isinstance(value, bool):
        raise ctx.error(f'{where} "{name}"', f"must be true or false, got {value!r}")
    return float(value) if kind == "Real" else value


def _format_values(values) -> list[str]:
    """Legend texts for the varied values: plain if all lie in [1e-3, 1e3), else all in
    scientific notation (2.8e4, 2.8e3, 2.8e2 as the paper writes them)."""
    if all(v == 0 or 1e-3 <= abs(v) < 1e3 for v in values):
        return [f"{v:.6g}" for v in values]
    out = []
    for v in values:
        m, e = f"{v:.6e}".split("e")
        out.append(f"{float(m):g}e{int(e)}")
    return out


UNIT_DISPLAY = {"N.m2": "N·m²", "kg.m2": "kg·m²", "m/s2": "m/s²"}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_")


# ---------------------------------------------------------------------------------------
# sections

def _profile_value(ctx: _Ctx, where: str, value):
    """A profile parameter as plain data: finite numbers as float, lists as tuples."""
    if isinstance(value, list):
        return tuple(_profile_value(ctx, f"{where}[{i}]", v) for i, v in enumerate(value))
    if not _is_number(value):
        raise ctx.error(where, f"must be a finite number, got {value!r}")
    return float(value)


def _parse_profile(ctx: _Ctx, where: str, data) -> Profile:
    """A registered profile (crane.profiles.PROFILES) with its parameters; the profile
    checks them itself."""
    if not isinstance(data, dict):
        raise ctx.error(where, f"must be a table with a 'profile' key, got {data!r}")
    kind = data.get("profile")
    if kind not in PROFILES:
        raise ctx.error(f"{where} profile", f"must be one of {', '.join(PROFILES)}, got {kind!r}")
    required, optional = profile_keys(kind)
    ctx.only(data, ("profile", *required, *optional), where)
    for k in required:
        if k not in data:
            raise ctx.error(where, f"missing key {k!r} ({profile_summary(kind)})")
    profile = Profile(kind, tuple((k, _profile_value(ctx, f"{where} {k}", v))
                                  for k, v in data.items() if k != "profile"))
    try:
        profile.velocity()
    except ProfileError as e:
        raise ctx.error(f"{where} {e.key}", e.message) from None
    return profile


def _parse_drive(ctx: _Ctx, data: dict) -> dict:
    drive = ctx.table(data, "drive", "top level")
    allowed = (*DRIVES, "trolleys")
    ctx.only(drive, allowed, "[drive]")
    if "trolleys" in drive and ("trolley1" in drive or "trolley2" in drive):
        raise ctx.error("[drive] trolleys", "give either 'trolleys' (both trolleys alike) or "
                        "'trolley1'/'trolley2', not both")
    out = {}
    for name in allowed:
        if name in drive:
            p = _parse_profile(ctx, f"[drive.{name}]", drive[name])
            v0 = p.velocity()(0.0)
            if abs(v0) > 1e-12:
                raise ctx.error(f"[drive.{name}]", f"the velocity at t = 0 must be 0 (the drives "
                                f"start at rest), got {v0:g} m/s")
            if name == "trolleys":
                out["trolley1"] = out["trolley2"] = p
            else:
                out[name] = p
    if not out:
        raise ctx.error("[drive]", "no drive given: add [drive.girder], [drive.trolleys], "
                        "[drive.trolley1] or [drive.trolley2]")
    return out


def _parse_vary(ctx: _Ctx, data: dict, base: dict):
    vary = ctx.table(data, "vary", "top level")
    ctx.only(vary, ("name", "unit", "description", "values", "labels", "parameters"), "[vary]")
    name = ctx.string(vary, "name", "[vary]")
    unit = ctx.string(vary, "unit", "[vary]", required=False, default="")
    description = ctx.string(vary, "description", "[vary]", required=False, default="")
    values = vary.get("values")
    if not (isinstance(values, list) and values and all(_is_number(v) for v in values)):
        raise ctx.error("[vary] values", f"must be a non-empty list of numbers, got {values!r}")
    if len(set(values)) != len(values):
        raise ctx.error("[vary] values", f"must be distinct, got {values!r}")
    labels = vary.get("labels")
    if labels is not None and not (isinstance(labels, list) and len(labels) == len(values)
                                   and all(isinstance(x, str) and x for x in labels)):
        raise ctx.error("[vary] labels", f"must be a list of {len(values)} non-empty strings (legend "
                        f"texts, one per value), got {labels!r}")
    params = vary.get("parameters")
    out = {}
    if isinstance(params, list) and params and all(isinstance(p, str) for p in params):
        for p in params:
            out[p] = tuple(_check_parameter_value(ctx, "[vary] parameters", p, v) for v in values)
    elif isinstance(params, dict) and params:
        for p, vs in params.items():
            w = "[vary.parameters]"
            if not isinstance(vs, list) or len(vs) != len(values):
                raise ctx.error(f'{w} "{p}"', f"must be a list of {len(values)} values, one per "
                                f"entry of [vary] values, got {vs!r}")
            out[p] = tuple(_check_parameter_value(ctx, w, p, v) for v in vs)
    else:
        raise ctx.error("[vary] parameters", "must be a list of FMU parameter names (each gets "
                        "the value itself) or a table name -> list of values, got "
                        f"{params!r}")
    for p in out:
        if p in base:
            raise ctx.error(f'[vary] parameters "{p}"', "is also set in [parameters] or "
                            "[initial]; set it in one place only")
    return name, unit, description, tuple(float(v) for v in values), out, labels


def _parse_parameters(ctx: _Ctx, data: dict) -> dict:
    params = ctx.table(data, "parameters", "top level", required=False) or {}
    out = {}
    for k, v in params.items():
        if k.startswith("init."):
            raise ctx.error(f'[parameters] "{k}"', "initial-state parameters belong in "
                            "[initial] (state = 'equilibrium' | 'undeformed', thetaX1, ...)")
        out[k] = _check_parameter_value(ctx, "[parameters]", k, v)
    return out


def _parse_initial(ctx: _Ctx, data: dict) -> dict:
    init = ctx.table(data, "initial", "top level")
    ctx.only(init, ("state", *INITIAL_ANGLES), "[initial]")
    state = init.get("state")
    if state not in INITIAL_STATES:
        raise ctx.error("[initial] state", f"must be one of {', '.join(map(repr, INITIAL_STATES))}, "
                        f"got {state!r}")
    out = {"init.equilibrium": INITIAL_STATES[state]}
    for k, fmi in INITIAL_ANGLES.items():
        if k in init:  # the range is the model's (checked with the whole run below)
            out[fmi] = ctx.number(init, k, "[initial]")
    return out


def _parse_reference(ctx: _Ctx, data: dict):
    ref = ctx.table(data, "reference", "top level", required=False)
    if ref is None:
        return None, {}
    ctx.only(ref, ("label", "parameters"), "[reference]")
    label = ctx.string(ref, "label", "[reference]")
    params = ctx.table(ref, "parameters", "[reference]")
    out = {}
    for k, v in params.items():
        out[k] = _check_parameter_value(ctx, "[reference.parameters]", k, v)
    return label, out


def _parse_figures(ctx: _Ctx, data: dict, name: str, has_reference: bool) -> tuple:
    figs = data.get("figure", [])
    if not isinstance(figs, list):
        raise ctx.error("[[figure]]", "must be an array of tables ([[figure]] entries)")
    out, files = [], set()
    for i, f in enumerate(figs):
        where = f"[[figure]] #{i + 1}"
        if not isinstance(f, dict):
            raise ctx.error(where, "must be a table")
        ctx.only(f, ("kind", "file", "title", "outputs", "output", "zoom", "reference"), where)
        kind = f.get("kind")
        if kind not in FIGURE_KINDS:
            raise ctx.error(f"{where} kind", f"must be one of {', '.join(FIGURE_KINDS)}, got {kind!r}")
        file = ctx.string(f, "file", where, required=False, default=f"{name}_{i + 1}_{kind}.png")
        if not re.fullmatch(r"[A-Za-z0-9_.+-]+\.png", file):
            raise ctx.error(f"{where} file", f"must be a plain file name ending in .png, got {file!r}")
        if file in files:
            raise ctx.error(f"{where} file", f"{file!r} is used by another figure")
        files.add(file)
        title = ctx.string(f, "title", where, required=False, default="")
        outputs: tuple = ()
        if kind == "timeseries":
            o = f.get("outputs")
            if not (isinstance(o, list) and o and all(isinstance(x, str) for x in o)):
                raise ctx.error(f"{where} outputs", f"must be a non-empty list of output names, got {o!r}")
            outputs = tuple(o)
        elif kind == "deviation":
            o = f.get("output")
            if not isinstance(o, str):
                raise ctx.error(f"{where} output", f"must be an output name, got {o!r}")
            outputs = (o,)
            if not has_reference:
                raise ctx.error(f"{where} kind", "'deviation' needs a [reference] run")
        elif "outputs" in f or "output" in f:
            raise ctx.error(where, f"a {kind!r} figure takes no outputs")
        for o in outputs:
            if o not in OUTPUT_NAMES:
                raise ctx.error(f'{where} outputs "{o}"', f"unknown output; the FMU's outputs are: "
                                f"{', '.join(OUTPUT_NAMES)}")
        zoom = None
        if "zoom" in f:
            z = f["zoom"]
            if kind != "timeseries":
                raise ctx.error(f"{where} zoom", "only a 'timeseries' figure takes a zoom")
            if not (isinstance(z, list) and len(z) == 2 and all(_is_number(x) for x in z) and z[0] < z[1]):
                raise ctx.error(f"{where} zoom", f"must be [t_start, t_end] with t_start < t_end, got {z!r}")
            zoom = (float(z[0]), float(z[1]))
        reference = f.get("reference", True)
        if not isinstance(reference, bool):
            raise ctx.error(f"{where} reference", f"must be true or false, got {reference!r}")
        out.append(Figure(kind, file, title, outputs, zoom, reference and has_reference))
    return tuple(out)


# ---------------------------------------------------------------------------------------

def _where(name: str, run: Run, base: dict, vparams: dict, ref_params: dict) -> str:
    """Where the file sets the parameter the model rejected (or the run, for a rule between
    parameters)."""
    initial = {fmi: k for k, fmi in INITIAL_ANGLES.items()}
    if name in vparams:
        return f'[vary] ({run.label}) "{name}"'
    if run.reference and name in ref_params:
        return f'[reference.parameters] "{name}"'
    if name in initial:
        return f"[initial] {initial[name]}"
    if name in base:
        return f'[parameters] "{name}"'
    return "[reference]" if run.reference else f"[vary] ({run.label})"


def read_toml(path: Path, kind: str = "scenario") -> dict:
    """The TOML file's tables; ScenarioError if there is no such file or it is not TOML."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such {kind} file") from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path.name}: not valid TOML: {e}") from None


def load(path) -> Scenario:
    """Read and validate one scenario file; raise ScenarioError naming the bad key."""
    path = Path(path)
    return parse(path, read_toml(path))


def parse(path: Path, data: dict, table: str = "") -> Scenario:
    """Validate a scenario given as TOML data: a scenario file's (``table`` empty) or a table
    of another file, e.g. a sweep file's inline base (``table="base"``): there errors name
    ``[base.parameters]`` etc., figures are not taken and [vary] is optional (without it the
    scenario has one run, "base", of its parameters)."""
    ctx = _Ctx(path, table)
    ctx.only(data, ("scenario", "parameters", "initial", "vary", "drive", "reference")
             + (() if table else ("figure",)), "top level")

    sc = ctx.table(data, "scenario", "top level")
    ctx.only(sc, ("name", "title", "description", "duration", "step"), "[scenario]")
    name = ctx.string(sc, "name", "[scenario]", required=False, default=path.stem)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise ctx.error("[scenario] name", f"must be a plain name (letters, digits, _ . -), got {name!r}")
    title = ctx.string(sc, "title", "[scenario]", required=False, default=name)
    description = ctx.string(sc, "description", "[scenario]", required=False, default="")
    duration = ctx.number(sc, "duration", "[scenario]", positive=True)
    step = ctx.number(sc, "step", "[scenario]", positive=True)
    n = duration / step
    if abs(n - round(n)) > 1e-9 * n:
        raise ctx.error("[scenario] step", f"duration ({duration:g} s) must be a whole number "
                        f"of steps ({step:g} s)")
    if round(n) > MAX_STEPS:
        raise ctx.error("[scenario] step", f"{round(n)} steps: at most {MAX_STEPS}")

    base = _parse_parameters(ctx, data)
    base.update(_parse_initial(ctx, data))
    if table and "vary" not in data:
        vname, vunit, vdesc, values, vparams, vlabels = "", "", "", (), {}, None
    else:
        vname, vunit, vdesc, values, vparams, vlabels = _parse_vary(ctx, data, base)
    drive = _parse_drive(ctx, data)
    ref_label, ref_params = _parse_reference(ctx, data)
    figures = _parse_figures(ctx, data, name, ref_label is not None)

    runs = []
    ids = set()
    texts = _format_values(values)
    for i, v in enumerate(values):
        sv = dict(base)
        for p, vs in vparams.items():
            sv[p] = vs[i]
        label = (vlabels[i] if vlabels else
                 f"{vname} = {texts[i]}"
                 + (f" {UNIT_DISPLAY.get(vunit, vunit)}" if vunit and vunit != "1" else ""))
        rid = _slug(f"{vname}_{texts[i]}")
        if rid in ids:
            rid = f"{rid}_{i + 1}"
        ids.add(rid)
        runs.append(Run(name, rid, label, v, sv))
    if not values:
        runs.append(Run(name, "base", "base", None, dict(base)))
        ids.add("base")
    if ref_label is not None:
        sv = dict(base)
        sv.update(ref_params)
        rid = _slug(ref_label) or "reference"
        if rid in ids:
            rid += "_reference"
        runs.append(Run(name, rid, ref_label, None, sv, reference=True))

    # the model judges the whole parameter set of every run; the trolleys stay on the girder
    travel = drive_travel(drive, duration, step)
    for r in runs:
        try:
            p = r.parameters().validate()
        except ParameterError as e:
            raise ctx.error(_where(e.name, r, base, vparams, ref_params), str(e)) from None
        for k, x0 in (("trolley1", p.X1_0), ("trolley2", p.X2_0)):
            lowest, highest = x0 + travel[k][0], x0 + travel[k][1]
            if lowest < 0 or highest > p.L:
                bad = lowest if lowest < 0 else highest
                key = "trolleys" if "trolleys" in data["drive"] else k
                raise ctx.error(f"[drive.{key}]",
                                f"{k} would reach x = {bad:.3f} m ({r.label}), off the girder "
                                f"[0, girder.L = {p.L:g}] m")
    return Scenario(name, path, title, description, duration, step, base, vname, vunit, vdesc,
                    values, vparams, drive, ref_label, ref_params, figures, tuple(runs))


def load_all(paths) -> list[Scenario]:
    """Load several files; names must be unique (they name the output folders)."""
    scenarios, names = [], {}
    for p in paths:
        s = load(p)
        if s.name in names:
            raise ScenarioError(f"{Path(p).name}: [scenario] name: {s.name!r} is also the name of "
                                f"{names[s.name]}")
        names[s.name] = Path(p).name
        scenarios.append(s)
    return scenarios
