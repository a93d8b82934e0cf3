"""Figures of a sweep: each metric against each swept quantity, and heat maps.

``vs_<quantity>.png`` has one panel per metric against that quantity: lines for a grid (one
line per combination of the other quantities' values), points for samples. A two-quantity
grid also gets ``heatmaps.png``: each metric over both quantities. Failed runs (NaN
metrics) leave gaps ("failed" in the heat maps).

``python -m crane_scenarios.sweeps.figures RESULTS FOLDER`` (the sweep, pickled, on stdin)
draws them in a process of its own: the sweep's client calls it so that matplotlib and
pandas never enter the client's memory.
"""
from __future__ import annotations

import itertools
import pickle
import sys
from pathlib import Path

import numpy as np

from .metrics import METRICS

MAX_LINES = 12


def _label(q) -> str:
    return f"{q.name} ({q.unit})" if q.unit and q.unit != "1" else q.name


def _metric_label(m: str) -> str:
    return f"{m} ({METRICS[m][0]})"


def _panel_grid(ax, sweep, df, metric, j):
    q = sweep.quantities[j]
    others = [k for k in range(len(sweep.quantities)) if k != j]
    combos = list(itertools.product(*(sweep.quantities[k].values for k in others)))
    for combo in combos[:MAX_LINES]:
        sel = np.ones(len(df), bool)
        for k, v in zip(others, combo):
            sel &= df[sweep.quantities[k].name].to_numpy() == v
        part = df[sel].sort_values(q.name)
        text = ", ".join(f"{sweep.quantities[k].name} = {v:g}" for k, v in zip(others, combo))
        ax.plot(part[q.name], part[metric], marker="o", label=text or None)
    if others:
        ax.legend(fontsize=6, title=None if len(combos) <= MAX_LINES else
                  f"first {MAX_LINES} of {len(combos)}")


def _heat_map(ax, sweep, df, metric):
    qa, qb = sweep.quantities
    table = df.pivot_table(index=qb.name, columns=qa.name, values=metric, aggfunc="first",
                           dropna=False).reindex(index=list(qb.values), columns=list(qa.values))
    values = table.to_numpy(float)
    im = ax.imshow(values, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(qa.values)), [f"{v:g}" for v in qa.values], fontsize=7)
    ax.set_yticks(range(len(qb.values)), [f"{v:g}" for v in qb.values], fontsize=7)
    ax.set_xlabel(_label(qa), fontsize=8)
    ax.set_ylabel(_label(qb), fontsize=8)
    if values.size <= 64:
        lo, hi = im.get_clim()
        for (r, c), v in np.ndenumerate(values):
            light = np.isfinite(v) and hi > lo and (v - lo) / (hi - lo) > 0.6   # viridis: yellow
            ax.text(c, r, "failed" if not np.isfinite(v) else f"{v:.3g}", ha="center",
                    va="center", fontsize=6, color="black" if light else "white")
    ax.figure.colorbar(im, ax=ax).ax.tick_params(labelsize=7)
    ax.set_title(_metric_label(metric), fontsize=8)


def _panels(n: int):
    import matplotlib.pyplot as plt

    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes.flat[:n]


def draw(sweep, df, folder) -> list[Path]:
    """Write the sweep's figures into folder: ``vs_<quantity>.png`` (every metric against
    that quantity) and, for a two-quantity grid, ``heatmaps.png``; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for j, q in enumerate(sweep.quantities):
        fig, axes = _panels(len(sweep.metrics))
        for ax, metric in zip(axes, sweep.metrics):
            if sweep.design == "grid":
                _panel_grid(ax, sweep, df, metric, j)
            else:
                ax.plot(df[q.name], df[metric], ".", ms=2)
            ax.set_xlabel(_label(q), fontsize=8)
            ax.set_title(_metric_label(metric), fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        fig.suptitle(f"{sweep.title}: metrics against {q.name}", fontsize=10)
        fig.tight_layout()
        paths.append(folder / f"vs_{q.name}.png")
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    if sweep.design == "grid" and len(sweep.quantities) == 2:
        fig, axes = _panels(len(sweep.metrics))
        for ax, metric in zip(axes, sweep.metrics):
            _heat_map(ax, sweep, df, metric)
        fig.suptitle(f"{sweep.title}: metrics over {sweep.quantities[0].name} and "
                     f"{sweep.quantities[1].name}", fontsize=10)
        fig.tight_layout()
        paths.append(folder / "heatmaps.png")
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    return paths


def main(argv=None) -> int:
    import pandas as pd

    results, folder = argv if argv is not None else sys.argv[1:]
    draw(pickle.load(sys.stdin.buffer), pd.read_parquet(results), folder)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
