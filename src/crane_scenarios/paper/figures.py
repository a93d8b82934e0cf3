"""Paper-style figures of a scenario's runs (matplotlib, Agg backend, PNG).

Variants are drawn in solid colours, the reference run (the rigid "inelastic" crane) as a
black dashed line; every axis is labelled with its unit and every legend names the runs.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path


from crane.outputs import OUTPUTS

UNITS = {o.name: o.unit for o in OUTPUTS}
LABELS = {
    "cargo.x": "cargo x",
    "cargo.y": "cargo y",
    "cargo.z": "cargo height z (downward)",
    "rope1.thetaX": r"$\theta_x$ of rope 1",
    "rope2.thetaX": r"$\theta_x$ of rope 2",
    "rope1.thetaY": r"$\theta_y$ of rope 1",
    "rope2.thetaY": r"$\theta_y$ of rope 2",
    "cargo.pitch": "cargo pitch",
    "cargo.yaw": "cargo yaw",
    "girder.wMid": "girder deflection w at mid-span",
    "girder.vMid": "girder deflection v at mid-span",
}
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
REFERENCE_STYLE = dict(color="black", linestyle="--", linewidth=1.2)


def axis_label(name: str) -> str:
    unit = UNITS.get(name, "")
    return f"{LABELS.get(name, name)} ({unit})" if unit else LABELS.get(name, name)


def _styles(scenario, results):
    """(run, data, plot kwargs) for each run present, variants first, reference last."""
    out = []
    for i, run in enumerate(scenario.variants):
        if run.id in results:
            out.append((run, results[run.id], dict(color=COLORS[i % len(COLORS)], linewidth=1.0)))
    ref = scenario.reference
    if ref is not None and ref.id in results:
        out.append((ref, results[ref.id], dict(REFERENCE_STYLE)))
    return out


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _finish(fig, ax_with_legend, title, path):
    handles, labels = ax_with_legend.get_legend_handles_labels()
    fig.suptitle(title, fontsize=11)
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), frameon=False,
               fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def trajectory(scenario, results, fig_spec, path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    for run, r, style in _styles(scenario, results):
        if run.reference and not fig_spec.reference:
            continue
        ax.plot(r["cargo.x"], r["cargo.y"], label=run.label, **style)
        ax.plot(r["cargo.x"][0], r["cargo.y"][0], "o", color=style["color"], markersize=3)
    ax.set_xlabel(axis_label("cargo.x"))
    ax.set_ylabel(axis_label("cargo.y"))
    ax.grid(alpha=0.3)
    _finish(fig, ax, fig_spec.title, path)


def timeseries(scenario, results, fig_spec, path):
    plt = _plt()
    n = len(fig_spec.outputs)
    zoom = fig_spec.zoom
    ncols = 2 if zoom else 1
    fig, axes = plt.subplots(n, ncols, figsize=(11 if zoom else 9, 3.4 * n + 0.8), squeeze=False,
                             gridspec_kw={"width_ratios": [2.2, 1]} if zoom else None)
    styled = [s for s in _styles(scenario, results) if fig_spec.reference or not s[0].reference]
    for i, name in enumerate(fig_spec.outputs):
        ax = axes[i, 0]
        for run, r, style in styled:
            ax.plot(r["time"], r[name], label=run.label, **style)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(axis_label(name))
        ax.grid(alpha=0.3)
        if zoom:
            az = axes[i, 1]
            for run, r, style in styled:
                m = (r["time"] >= zoom[0]) & (r["time"] <= zoom[1])
                az.plot(r["time"][m], r[name][m], label=run.label, **style)
            az.set_xlim(*zoom)
            az.set_xlabel("time t (s)")
            az.set_ylabel(axis_label(name))
            az.set_title(f"zoom: {zoom[0]:g}-{zoom[1]:g} s", fontsize=9)
            az.grid(alpha=0.3)
            ax.axvspan(*zoom, color="0.85", alpha=0.5, linewidth=0)
    _finish(fig, axes[0, 0], fig_spec.title, path)


def deviation(scenario, results, fig_spec, path):
    plt = _plt()
    name = fig_spec.outputs[0]
    ref = scenario.reference
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for run, r, style in _styles(scenario, results):
        a1.plot(r["time"], r[name], label=run.label, **style)
    a1.set_ylabel(axis_label(name))
    a1.grid(alpha=0.3)
    r0 = results[ref.id]
    for run, r, style in _styles(scenario, results):
        if run.reference:
            continue
        a2.plot(r["time"], (r[name] - r0[name]) * 1e3, **style)
    a2.axhline(0.0, **REFERENCE_STYLE)
    a2.set_ylabel(f"{LABELS.get(name, name)} minus {ref.label} (mm)"
                  if UNITS.get(name) == "m" else f"{name} minus {ref.label} (1e-3 {UNITS.get(name, '')})")
    a2.set_xlabel("time t (s)")
    a2.grid(alpha=0.3)
    _finish(fig, a1, fig_spec.title, path)


KINDS = {"trajectory": trajectory, "timeseries": timeseries, "deviation": deviation}


def draw(scenario, results: dict, out_dir) -> list[Path]:
    """Draw every figure of the scenario into out_dir; return the paths written."""
    out_dir = Path(out_dir)
    paths = []
    for spec in scenario.figures:
        path = out_dir / spec.file
        if not spec.title:
            spec = dataclasses.replace(spec, title=scenario.title)
        KINDS[spec.kind](scenario, results, spec, path)
        paths.append(path)
    return paths
