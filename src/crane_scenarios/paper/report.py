"""report.md: the findings with their numbers and verdicts, then every scenario with its
set-up, its measurements and its figures."""
from __future__ import annotations

import time
from pathlib import Path

from crane.parameters import PARAMETERS

VERDICT = {True: "**holds**", False: "**does not hold**", None: "not evaluated"}


def _verdict(finding, result) -> str:
    """The verdict, and whether it is the one the finding's data (reproduced) records."""
    v = VERDICT[result.holds]
    if result.holds is False:
        v += " (not reproduced by this model; why below)" if not finding.reproduced else " (not reproduced)"
    elif result.holds and not finding.reproduced:
        v += " (recorded as not reproduced: see below)"
    return v


def _fmt(x, spec):
    try:
        if x != x:  # NaN
            return "–"
    except TypeError:
        return str(x)
    return format(x, spec)


def _findings_section(evaluated) -> list[str]:
    lines = ["## The paper's findings", "",
             "Each finding of the paper (as summarised in the model's specification), the "
             "criterion used to test it, the measured numbers, and whether it holds. Periods come "
             "from zero crossings (counted with hysteresis, so ripples do not add crossings) or "
             "from the highest spectral peak; amplitudes from the per-cycle peaks or half the "
             "range; \"θx\"/\"θy\" are the angles of rope 1 unless stated.", "",
             "| id | finding | verdict |", "|---|---|---|"]
    for f, r in evaluated:
        lines.append(f"| {f.id} | {f.claim} | {_verdict(f, r)} |")
    lines.append("")
    group = None
    for f, r in evaluated:
        if f.group != group:
            group = f.group
            lines += [f"### {group}", ""]
        lines += [f"**{f.id}. {f.claim}** — {_verdict(f, r)}", "",
                  f"*Criterion:* {f.criterion_text}", ""]
        if r.holds is None:
            lines += [f"*Not evaluated:* {r.note}.", ""]
            continue
        lines += [f"- {line}" for line in r.lines] + [""]
        if f.paper:
            lines += [f"*The paper:* {f.paper}", ""]
        if f.explanation and r.holds is False:
            lines += [f"*Why:* {f.explanation}", ""]
        elif f.explanation and not f.reproduced:
            lines += [f"*Recorded as not reproduced, because:* {f.explanation}", ""]
    return lines


def _run_table(scenario, metrics) -> list[str]:
    ms = [metrics[r.id] for r in scenario.runs if r.id in metrics]
    if not ms:
        return []
    if not ms[0].free_angle:  # not a pure girder travel or traverse: no free/forced swing
        lines = ["| run | z min–max (m) | z amplitude (mm) | z period (s) |", "|---|---|---|---|"]
        lines += [f"| {m.label} | {m.z_min:.4f}–{m.z_max:.4f} | {m.z_amplitude * 1e3:.1f} | "
                  f"{_fmt(m.z_period, '.4f')} |" for m in ms]
        return lines + [""]
    free = ms[0].free_angle.replace("theta", "θ").replace("X", "x").replace("Y", "y")
    forced = ms[0].forced_angle.replace("theta", "θ").replace("X", "x").replace("Y", "y")
    lines = [f"| run | z min–max (m) | z amplitude (mm) | z period (s) | {free} period (s) | "
             f"{free} amplitude (rad) | {free} modulation | {forced} peak-to-peak (rad) | "
             f"{forced} period (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for m in ms:
        lines.append(
            f"| {m.label} | {m.z_min:.4f}–{m.z_max:.4f} | {m.z_amplitude * 1e3:.1f} | "
            f"{_fmt(m.z_period, '.4f')} | {_fmt(m.free_period, '.4f')} | "
            f"{_fmt(m.free_amplitude, '.4f')} | {_fmt(100 * m.free_modulation, '.1f')} % | "
            f"{_fmt(m.forced_peak_to_peak, '.3e')} | {_fmt(m.forced_period, '.4f')} |")
    return lines + [""]


def _setup(scenario) -> list[str]:
    s = scenario
    lines = []
    if s.description:
        lines += [" ".join(s.description.split()), ""]
    vals = ", ".join(r.label.split(" = ", 1)[-1] for r in s.variants)
    vparams = ", ".join(f"`{p}`" for p in s.vary_parameters)
    lines.append(f"- varied: **{s.vary_name}**{f' ({s.vary_description})' if s.vary_description else ''}"
                 f" = {vals}, written to {vparams}")
    if any(tuple(vs) != tuple(s.values) for vs in s.vary_parameters.values()):
        for p, vs in s.vary_parameters.items():
            lines.append(f"  - `{p}` = {', '.join(f'{v:g}' for v in vs)}")
    for name, prof in s.drive.items():
        d = prof.as_dict()
        kind = d.pop("profile")
        lines.append(f"- drive `{name}`: {kind} " + ", ".join(f"{k} = {v}" for k, v in d.items()))
    init = ("static equilibrium" if s.runs[0].parameters().equilibrium
            else "undeformed (all elastic coordinates zero)")
    angles = ", ".join(f"{k.split('.')[1]} = {v:g} rad" for k, v in s.parameters.items()
                       if k.startswith("init.theta"))
    lines.append(f"- initial state: {init}{'; ' + angles if angles else ''}")
    lines.append(f"- {s.duration:g} s, communication step {s.step:g} s")
    if s.reference is not None:
        ref = ", ".join(f"`{k}` = {v}" for k, v in s.reference_parameters.items())
        lines.append(f"- reference run \"{s.reference.label}\" (dashed in the figures): {ref}")
    changed = {k: v for k, v in s.parameters.items() if not k.startswith("init.")}
    if changed:
        lines.append("- parameters set by the file: " + ", ".join(
            f"`{k}` = {v:g}" if isinstance(v, float) else f"`{k}` = {v}" for k, v in changed.items()))
    return lines + [""]


def _value(v) -> str:
    return str(v).lower() if isinstance(v, bool) else f"{v:g}"


def parameter_table(scenario) -> list[str]:
    """Every parameter of every run (the table's, crane.PARAMETERS), the baseline beside
    them; a value that differs from the baseline in bold."""
    runs = [(r.label, r.parameters().to_fmi()) for r in scenario.runs]
    lines = ["| parameter | unit | baseline | " + " | ".join(label for label, _ in runs) + " |",
             "|---|---|---|" + "---|" * len(runs)]
    for spec in PARAMETERS:
        cells = [_value(values[spec.name]) if values[spec.name] == spec.start
                 else f"**{_value(values[spec.name])}**" for _, values in runs]
        lines.append(f"| `{spec.name}` | {spec.unit} | {_value(spec.start)} | " + " | ".join(cells) + " |")
    return lines + [""]


def write(path, scenarios, measured, evaluated, fmu_path=None, seconds=None,
          animation=None) -> Path:
    path = Path(path)
    held = sum(1 for _, r in evaluated if r.holds)
    failed = [f.id for f, r in evaluated if r.holds is False]
    lines = ["# Elastic dual-trolley crane: the paper's scenarios", "",
             f"Generated by `crane-scenarios` on {time.strftime('%Y-%m-%d %H:%M')}"
             + (f" with the FMU `{Path(fmu_path).name}`" if fmu_path else "")
             + (f" in {seconds:.1f} s" if seconds is not None else "") + ". "
             f"Scenarios: {', '.join(s.name for s in scenarios)}. "
             f"Every run went through the FMU with fmpy; its time series is the CSV next to the "
             f"figures (one row per communication step, SI units, angles in rad).", "",
             f"Findings: {held} hold, {len(failed)} do not hold"
             + (f" ({', '.join(failed)})" if failed else "")
             + f", {sum(1 for _, r in evaluated if r.holds is None)} not evaluated.", ""]
    if animation:
        lines += [f"![The crane in motion: {animation} (crane-scenarios animate)]({animation})", ""]
    lines += [
        "The model: a simply supported elastic girder (N sine modes in each bending plane), two "
        "driven trolleys on it, two axially elastic ropes with distributed mass (M axial modes "
        "each) and a rigid cargo hung from both ropes, its lug distance held by a constraint. "
        "The drives are kinematic: the FMU takes the girder's and the trolleys' accelerations, "
        "held constant over each communication step, and this tool feeds them to fmpy as an "
        "input table on the communication grid, so each step applies exactly the acceleration "
        "of the velocity profile's step. The \"inelastic\" reference (dashed in every figure) is "
        "the same crane with a rigid girder and inextensible ropes (N = M = 0). The paper's "
        "cases start *undeformed*: girder and ropes drop into their static deflection at t = 0 "
        "and, without damping, keep oscillating about it; the validation starts from static "
        "equilibrium.", ""]
    lines += _findings_section(evaluated)
    lines += ["## Scenarios", ""]
    for s in scenarios:
        _, metrics = measured[s.name]
        lines += [f"### {s.title}", "", f"File `{s.path.name}`.", ""]
        lines += _setup(s)
        lines += ["<details><summary>All parameters of every run</summary>", ""]
        lines += parameter_table(s) + ["</details>", ""]
        lines += _run_table(s, metrics)
        lines.append("Time series: " + ", ".join(f"[{r.label}]({s.name}/{r.id}.csv)" for r in s.runs)
                     + ".")
        lines.append("")
        for fig in s.figures:
            lines += [f"![{fig.title or fig.file}]({s.name}/{fig.file})", ""]
    path.write_text("\n".join(lines))
    return path
