"""Drive profiles of a scenario: velocity functions, and the FMU's input signal.

A scenario gives each drive (girder travel, trolley 1, trolley 2) a *velocity* profile; the
FMU takes *accelerations* held constant over each communication step. On a grid of step dt the
acceleration held over [t_k, t_k + dt] is (v(t_k + dt) - v(t_k)) / dt (``crane.profiles``), so
the drive velocity is exact at every grid point.

fmpy applies an input at the start of each communication step, at t_k, interpolating the
input table linearly. A table sampled on the same grid (t_k, a(t_k)) therefore gives exactly
a(t_k) over [t_k, t_k + dt]: the piecewise-constant acceleration, with no events and no
interpolation error.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

import crane
from crane import profiles
from crane.outputs import INPUT_NAMES
from crane.profiles import step_accelerations

DRIVES = ("girder", "trolley1", "trolley2")  # the order of INPUT_NAMES


def profile_keys(kind: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(required, optional) parameter names of the registered profile kind."""
    params = inspect.signature(profiles.PROFILES[kind]).parameters.values()
    return (tuple(p.name for p in params if p.default is inspect.Parameter.empty),
            tuple(p.name for p in params if p.default is not inspect.Parameter.empty))


def profile_summary(kind: str) -> str:
    """'kind(key, ...): the first line of its docstring', for messages."""
    make = profiles.PROFILES[kind]
    required, optional = profile_keys(kind)
    doc = (inspect.getdoc(make) or "").split("\n\n")[0].replace("\n", " ")
    return f"{kind}({', '.join((*required, *optional))})" + (f": {doc}" if doc else "")


@dataclass(frozen=True)
class Profile:
    """A drive's velocity profile as written in a scenario file: a registered kind
    (``crane.profiles.PROFILES``) and its parameters, data only."""

    kind: str
    values: tuple  # (key, value) pairs, in the file's order; lists as tuples

    def velocity(self) -> profiles.Velocity:
        """v(t) in m/s; ProfileError if the parameters do not make a profile of this kind."""
        return profiles.PROFILES[self.kind](**dict(self.values))

    def as_dict(self) -> dict:
        return {"profile": self.kind, **{k: v for k, v in self.values}}


def accelerations(drive: dict[str, Profile], dt: float):
    """accel(t) -> (a_girder, a_trolley1, a_trolley2) to hold over [t, t + dt]."""
    return step_accelerations(dt, **{k: p.velocity() for k, p in drive.items()})


def grid(duration: float, dt: float) -> np.ndarray:
    """The communication points 0, dt, 2 dt, ... as fmpy computes them (k * dt)."""
    return np.arange(int(round(duration / dt)) + 1) * dt


def acceleration_table(drive: dict[str, Profile], t: np.ndarray, dt: float) -> np.ndarray:
    """The accelerations (m/s2) held over [t_k, t_k + dt]: a row per t_k, a column per drive."""
    accel = accelerations(drive, dt)
    return np.array([accel(tk) for tk in t]).reshape(len(t), len(DRIVES))


def input_signal(drive: dict[str, Profile], duration: float, dt: float) -> np.ndarray:
    """fmpy input table: 'time' and the three acceleration inputs, one row per grid point."""
    t = grid(duration, dt)
    values = acceleration_table(drive, t, dt)
    table = np.zeros(len(t), dtype=[("time", float)] + [(name, float) for name in INPUT_NAMES])
    table["time"] = t
    for j, name in enumerate(INPUT_NAMES):
        table[name] = values[:, j]
    return table


def drive_travel(drive: dict[str, Profile], duration: float, dt: float) -> dict:
    """drive -> (lowest, highest) displacement (m) from its start over the run, between the
    grid points too, as the model moves the drives (``crane.drive_states``,
    ``crane.drive_range``)."""
    a = acceleration_table(drive, grid(duration, dt)[:-1], dt)
    out = {}
    for j, name in enumerate(DRIVES):
        if name not in drive:
            out[name] = (0.0, 0.0)
            continue
        x, v = crane.drive_states(0.0, 0.0, a[:, j], dt)
        ranges = np.array([crane.drive_range(x[i], v[i], a[i, j], dt) for i in range(len(a))])
        out[name] = (float(ranges[:, 0].min()), float(ranges[:, 1].max()))
    return out
