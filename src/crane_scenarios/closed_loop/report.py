"""Figures and the report section of the closed-loop scenarios (closed_loop_scenarios)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .moves import ELASTIC, MODES, MOVES
from ..paper.figures import COLORS, _plt

MODE_LABELS = {"trapezoid": "trapezoid (open loop)", "zvd": "ZVD", "lqr": "LQR (rigid design)",
               ELASTIC: "LQR (elastic design)"}


def _modes(sc):
    return [*MODES, *([ELASTIC] if sc.elastic_design else [])]


def figures(sc, folder: Path) -> list[Path]:
    """Per variant: swing angle of rope 1 and drive position against time, every mode; and a
    bar chart of the residual swing per variant and mode (from the CSVs in folder)."""
    from fmpy.util import read_csv
    plt = _plt()
    drive, _, _, angles = MOVES[sc.move]
    paths = []
    for quantity, unit, file in ((angles[0], "rad", "swing"), (drive, "m", "position")):
        fig, axes = plt.subplots(len(sc.variants), 1, figsize=(8, 2.4 * len(sc.variants)), sharex=True,
                                 squeeze=False)
        for ax, v in zip(axes[:, 0], sc.variants):
            for color, mode in zip(COLORS, _modes(sc)):
                r = read_csv(str(folder / f"{v.id}_{mode}.csv"))
                ax.plot(r["time"], r[quantity], color=color, linewidth=1.0, label=MODE_LABELS[mode])
            ax.set_title(v.label, fontsize=9)
            ax.set_ylabel(f"{quantity} ({unit})")
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel("time (s)")
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.suptitle(f"{sc.title}: {quantity}", fontsize=11)
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False, fontsize=8)
        fig.tight_layout(rect=(0, 0.05, 1, 0.97))
        path = folder / f"{sc.name}_{file}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def bar_chart(sc, measured: dict, folder: Path) -> Path:
    """Residual swing and late oscillation per variant and mode, log scale."""
    plt = _plt()
    modes = _modes(sc)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.4), sharex=True)
    width = 0.8 / len(modes)
    x = np.arange(len(sc.variants))
    for ax, key, label, title in (
            (axes[0], "residual", "residual swing (rad)", "max |θ| over the 20 s after arrival"),
            (axes[1], "oscillation", "late oscillation (rad)", "half the peak-to-peak θ over the last 10 s of those 20")):
        for i, (color, mode) in enumerate(zip(COLORS, modes)):
            values = [measured[v.id, mode][key] for v in sc.variants]
            ax.bar(x + (i - (len(modes) - 1) / 2) * width, values, width, color=color, label=MODE_LABELS[mode])
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.set_title(f"{sc.title}: {title}", fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    axes[1].set_xticks(x, [v.label for v in sc.variants], fontsize=8)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    path = folder / f"{sc.name}_residual.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _f(x, spec):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _table(sc, m) -> list[str]:
    base = sc.variants[0]
    lines = ["| variant | controller | arrival (s) | × trapezoid's | residual swing (rad) | trapezoid's / it | late swing (rad) | late oscillation (rad) | final error (m) | max \\|a\\| (m/s²) | max \\|v\\| (m/s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v in sc.variants:
        plain = m[v.id, "trapezoid"]
        for mode in _modes(sc):
            r = m[v.id, mode]
            lines.append(f"| {v.label} | {MODE_LABELS[mode]} | {_f(r['arrival'], '.2f')} | "
                         f"{_f(r['arrival'] / plain['arrival'], '.2f')} | {_f(r['residual'], '.3g')} | "
                         f"{_f(plain['residual'] / r['residual'], '.1f')} | {_f(r['late'], '.2e')} | "
                         f"{_f(r['oscillation'], '.2e')} | "
                         f"{_f(r['final_error'], '.1e')} | "
                         f"{_f(r['max_a'], '.4g')} | {_f(r['max_v'], '.4g')} |")
    del base
    return lines


def finding(sc, m) -> list[str]:
    """Degradation of each controller on the soft variants relative to the baseline (the
    first variant), and what the elastic design recovers, in numbers."""
    base = sc.variants[0]
    lines = []
    for v in sc.variants[1:]:
        parts = []
        for mode in ("zvd", "lqr"):
            b, s = m[base.id, mode], m[v.id, mode]
            parts.append(f"{MODE_LABELS[mode]} {_f(b['residual'], '.3g')} → {_f(s['residual'], '.3g')} rad "
                         f"({_f(s['residual'] / b['residual'], '.2f')}×; late oscillation {_f(b['oscillation'], '.2g')} → "
                         f"{_f(s['oscillation'], '.2g')} rad, {_f(s['oscillation'] / b['oscillation'], '.2g')}×)")
        text = f"- **{v.label}**: residual swing " + "; ".join(parts)
        if sc.elastic_design:
            e, r = m[v.id, ELASTIC], m[v.id, "lqr"]
            text += (f". Designed on the elastic linearization the LQR leaves {_f(e['residual'], '.3g')} rad "
                     f"({_f(e['residual'] / r['residual'], '.2f')}× the rigid design's, "
                     f"{_f(e['residual'] / m[base.id, 'lqr']['residual'], '.2f')}× the baseline's), late oscillation "
                     f"{_f(e['oscillation'], '.2g')} rad ({_f(e['oscillation'] / r['oscillation'], '.2g')}× the rigid design's), and arrives at "
                     f"{_f(e['arrival'], '.2f')} s (rigid design {_f(r['arrival'], '.2f')} s)")
        lines.append(text + ".")
    return lines


def write(path: Path, scenarios, measured: dict, fmus, seconds: float, animation=None) -> Path:
    lines = ["# Closed-loop anti-sway control", "",
             f"FMUs: `{Path(fmus[0]).name}`, `{Path(fmus[1]).name}`; master: fmpy in libcosim's "
             f"(Jacobi) order; {sum(len(v) for v in measured.values())} runs in {seconds:.1f} s.",
             "Residual swing: max |θ| of both ropes in the move's plane over the 20 s after arrival; "
             "late swing: the same over the last 10 s of those 20 (the oscillation left, without the "
             "cargo's lean while it is positioned); late oscillation: half the peak-to-peak range of "
             "each angle over those 10 s (the swing about where the rope hangs: an elastic girder's "
             "sag leaves the ropes a static angle, which the late swing includes); "
             "arrival: the drive first within 1 cm of the target and staying there. The controller "
             "is designed once on the rigid crane (N = M = 0), except *LQR (elastic design)*, designed "
             "on each variant's own elastic linearization.", ""]
    if animation:
        lines += [f"![The move under the trapezoid and under the LQR ({animation})]({animation})", ""]
    for sc in scenarios:
        m = measured[sc.name]
        folder = path.parent / sc.name
        bar_chart(sc, m, folder)
        lines += [f"## {sc.title}", "", f"`{sc.path.name}`: {sc.move}, {sc.distance:g} m, "
                  f"{sc.duration:g} s at {sc.step:g} s; limits " +
                  ", ".join(f"{k} = {x:g}" for k, x in sc.controller.items() if k.startswith("limit.")), "",
                  *_table(sc, m), "", "**Finding** (relative to the baseline):", "", *finding(sc, m), "",
                  f"![swing]({sc.name}/{sc.name}_swing.png)", f"![position]({sc.name}/{sc.name}_position.png)",
                  f"![residual]({sc.name}/{sc.name}_residual.png)", ""]
    path.write_text("\n".join(lines) + "\n")
    return path
