"""Direct solve: parameters + drive accelerations -> time series, without the FMU."""
from __future__ import annotations

from typing import Callable

import numpy as np

from .model import CraneModel
from .outputs import OUTPUT_NAMES
from .parameters import Parameters

RESULT_DTYPE = np.dtype([("time", float)] + [(name, float) for name in OUTPUT_NAMES])


def simulate(params: Parameters, t_end: float, dt: float,
             accel: Callable[[float], tuple[float, float, float]] | None = None,
             t0: float = 0.0, **solver) -> np.ndarray:
    """Run from t0 to t_end with outputs every dt (s).

    accel(t) gives the drive accelerations (girder, trolley 1, trolley 2) in m/s2 to hold
    over [t, t + dt], as an FMU importer holds its inputs over a communication step.
    Returns a structured array like fmpy's: field 'time' and one field per output.
    solver: rtol, atol, h_max of CraneModel.
    """
    model = CraneModel(params, t0=t0, **solver)
    steps = int(round((t_end - t0) / dt))
    rows = np.empty((steps + 1, len(OUTPUT_NAMES) + 1))
    times = t0 + dt * np.arange(steps + 1)
    rows[:, 0] = times
    rows[0, 1:] = model.outputs()
    for i in range(steps):
        model.advance(times[i + 1], accel(times[i]) if accel else (0.0, 0.0, 0.0))
        rows[i + 1, 1:] = model.outputs()
    return rows.view(RESULT_DTYPE).reshape(-1)
