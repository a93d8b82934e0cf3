"""The prescribed drives under piecewise-constant accelerations, as the C core moves them.

The FMU's inputs are accelerations held over each communication step; these functions
give the positions and speeds that result, from the core's one formula (``drives.c``), for
checks made before a run (a trolley that would leave the girder, say).
"""
from __future__ import annotations

import ctypes

import numpy as np

from . import native

_dbl = ctypes.c_double


def drive_range(x: float, v: float, a: float, dt: float) -> tuple[float, float]:
    """Lowest and highest position (m) over a step of dt (s) of a drive at x (m) with
    speed v (m/s) and acceleration a (m/s2)."""
    lo, hi = _dbl(), _dbl()
    native.lib.crane_drive_range(x, v, a, dt, ctypes.byref(lo), ctypes.byref(hi))
    return lo.value, hi.value


def drive_states(x0: float, v0: float, accelerations, dt: float):
    """Positions (m) and speeds (m/s) at the grid points 0, dt, 2 dt, ... of one drive that
    starts at x0, v0 and holds accelerations[i] (m/s2) over [i dt, (i + 1) dt]."""
    acc = np.asarray(accelerations, dtype=float)
    x, v = np.empty(acc.size + 1), np.empty(acc.size + 1)
    x[0], v[0] = x0, v0
    drv, a = (_dbl * 6)(), (_dbl * 3)()
    pos, vel = (_dbl * 3)(), (_dbl * 3)()
    for i, ai in enumerate(acc):
        drv[0], drv[1], a[0] = x[i], v[i], ai
        native.lib.crane_drives_at(drv, a, dt, pos, vel)
        x[i + 1], v[i + 1] = pos[0], vel[0]
    return x, v
