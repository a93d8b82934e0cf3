"""Drive velocity profiles, registered by name, and their piecewise-constant accelerations.

A profile is made by a function of its parameters (keyword arguments, SI units) that checks
them, raising :class:`ProfileError` naming the one at fault, and returns the velocity
v(t) (m/s, t in s). ``@profile("name")`` registers such a function (a class works too) in
``PROFILES``; the scenario files then take it as ``profile = "name"`` with its parameters
as keys. Nothing else needs to know a profile.

The drives take an acceleration held constant over each communication step. A velocity
profile v(t) becomes, on a grid of step dt, the accelerations (v(t + dt) - v(t)) / dt: the
velocity is then exact at every grid point and, for a trapezoid whose corners lie on the
grid, everywhere.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

Velocity = Callable[[float], float]

PROFILES: dict[str, Callable[..., Velocity]] = {}


class ProfileError(ValueError):
    """A profile parameter that cannot be used; key names it (e.g. ``"steps[1]"``)."""

    def __init__(self, key: str, message: str):
        self.key, self.message = key, message
        super().__init__(f"{key}: {message}")


def profile(name: str):
    """Register make(**parameters) -> v(t) as the drive profile called name."""
    def register(make):
        PROFILES[name] = make
        return make
    return register


@profile("trapezoid")
@dataclass(frozen=True)
class Trapezoid:
    """0 -> v_max at constant acceleration over [t0, t1], cruise to t2, back to 0 at t3 (m/s, s)."""

    v_max: float
    t0: float
    t1: float
    t2: float
    t3: float

    def __post_init__(self):
        if not self.t0 < self.t1 <= self.t2 < self.t3:
            raise ProfileError("t0..t3", "times must satisfy t0 < t1 <= t2 < t3, got "
                               + ", ".join(f"{k} = {getattr(self, k):g}" for k in ("t0", "t1", "t2", "t3")))

    def __call__(self, t: float) -> float:
        if t <= self.t0 or t >= self.t3:
            return 0.0
        if t < self.t1:
            return self.v_max * (t - self.t0) / (self.t1 - self.t0)
        if t <= self.t2:
            return self.v_max
        return self.v_max * (self.t3 - t) / (self.t3 - self.t2)


def adams_step(t: float, t0: float, h0: float, t1: float, h1: float) -> float:
    """ADAMS's STEP function: cubic from h0 at t0 to h1 at t1, flat outside."""
    x = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
    return h0 + (h1 - h0) * x * x * (3 - 2 * x)


@profile("adams_steps")
@dataclass(frozen=True)
class AdamsSteps:
    """Sum of ADAMS's cubic STEP functions, each [t0, h0, t1, h1]: the velocity goes from h0
    at t0 to h1 at t1 (m/s, s); the validation's travel velocity."""

    steps: tuple[tuple[float, float, float, float], ...]

    def __post_init__(self):
        if not isinstance(self.steps, (list, tuple)) or not self.steps:
            raise ProfileError("steps", f"must be a non-empty list of [t0, h0, t1, h1], got {self.steps!r}")
        for i, s in enumerate(self.steps):
            if not (isinstance(s, (list, tuple)) and len(s) == 4 and all(_is_number(x) for x in s)):
                raise ProfileError(f"steps[{i}]", f"must be a list of four numbers [t0, h0, t1, h1], got {s!r}")
            if not s[0] < s[2]:
                raise ProfileError(f"steps[{i}]", f"needs t0 < t1, got t0 = {s[0]:g}, t1 = {s[2]:g}")
        object.__setattr__(self, "steps", tuple(tuple(float(x) for x in s) for s in self.steps))

    def __call__(self, t: float) -> float:
        return sum(adams_step(t, *s) for s in self.steps)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _zero(t: float) -> float:
    return 0.0


def step_accelerations(dt: float, girder: Velocity | None = None,
                       trolley1: Velocity | None = None, trolley2: Velocity | None = None):
    """accel(t) -> (a_girder, a_trolley1, a_trolley2), m/s2, to hold over [t, t + dt]."""
    fs = [f or _zero for f in (girder, trolley1, trolley2)]

    def accel(t: float) -> tuple[float, float, float]:
        return tuple((f(t + dt) - f(t)) / dt for f in fs)

    return accel
