"""Latin hypercube samples of a sweep's quantities (scipy.stats.qmc), drawn in a child process.

Importing scipy.stats costs a process about 60 MiB that it keeps for good; the sweep's client
draws the samples when it loads the sweep file and would carry them through the whole sweep
(docs/sweeps.md: the client's memory). :func:`latin_hypercube` therefore runs the
sampler in ``python -m crane_scenarios.sweeps.samples`` and reads the points back as JSON
(floats round-trip exactly).
"""
from __future__ import annotations

import json
import subprocess
import sys


def sample(distributions, n: int, seed: int) -> list[list[float]]:
    """n points, one stratum per sample in every dimension (scipy's LatinHypercube, seeded),
    mapped through each distribution (kind, a, b): uniform [a, b], loguniform [a, b], normal
    (mean a, standard deviation b)."""
    from scipy.stats import norm, qmc

    u = qmc.LatinHypercube(d=len(distributions), seed=seed).random(n)
    cols = []
    for j, (kind, a, b) in enumerate(distributions):
        if kind == "uniform":
            cols.append(a + (b - a) * u[:, j])
        elif kind == "loguniform":
            cols.append(a * (b / a) ** u[:, j])
        else:
            cols.append(norm.ppf(u[:, j], loc=a, scale=b))
    return [[float(c[i]) for c in cols] for i in range(n)]


def latin_hypercube(distributions, n: int, seed: int) -> list[tuple[float, ...]]:
    """:func:`sample`, computed in a child process."""
    spec = {"distributions": [list(d) for d in distributions], "n": n, "seed": seed}
    proc = subprocess.run([sys.executable, "-m", __name__], input=json.dumps(spec),
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"the Latin hypercube sampler failed:\n{proc.stderr[-3000:]}")
    return [tuple(p) for p in json.loads(proc.stdout)]


def main() -> int:
    spec = json.load(sys.stdin)
    json.dump(sample(spec["distributions"], spec["n"], spec["seed"]), sys.stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
