"""The numbers behind the findings: per-run measurements of a scenario's results.

For each run of a scenario this measures the cargo's vertical oscillation (range, amplitude,
dominant period), the *free* swing (the angle across the direction of motion, started at
0.05 rad: period from zero crossings, per-cycle amplitude, envelope modulation), the *forced*
swing (the angle along the motion: mean over the acceleration, cruise and deceleration
phases, peak-to-peak, period by a sine fit within the acceleration and deceleration
phases), the deviation from the reference run, and how far rope 1 and rope 2 differ.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..common import analysis as A
from ..common.drives import acceleration_table, grid

FREE_FORCED = {"girder": ("thetaX", "thetaY"), "trolleys": ("thetaY", "thetaX")}
ALONG = {"girder": "cargo.y", "trolleys": "cargo.x"}


@dataclass(frozen=True)
class Phases:
    """The drive's acceleration, cruise and deceleration windows (s) and its mean
    acceleration (m/s2) over the first and the last."""

    accelerate: tuple[float, float]
    cruise: tuple[float, float]
    decelerate: tuple[float, float]
    a_accelerate: float
    a_decelerate: float

    @property
    def windows(self):
        return (self.accelerate, self.cruise, self.decelerate)


def drive_phases(scenario) -> Phases | None:
    """Phases of the driving axis (girder, or trolley 1 for a traverse), or None if the
    profile is not accelerate - cruise - decelerate."""
    dt = scenario.step
    t = grid(scenario.duration, dt)[:-1]
    axis = 0 if scenario.motion == "girder" else 1
    a = acceleration_table(scenario.drive, t, dt)[:, axis]
    tol = 1e-9 * max(np.abs(a).max(), 1e-300)
    pos, neg = np.flatnonzero(a > tol), np.flatnonzero(a < -tol)
    if not len(pos) or not len(neg) or pos[-1] > neg[0]:
        return None
    acc = (t[pos[0]], t[pos[-1]] + dt)
    dec = (t[neg[0]], t[neg[-1]] + dt)
    if scenario.drive[("girder", "trolley1")[axis]].velocity()(acc[1]) < 0:
        return None  # moving backwards: not the accelerate-cruise-decelerate shape
    return Phases(acc, (acc[1], dec[0]), dec, float(a[pos].mean()), float(a[neg].mean()))


@dataclass
class RunMetrics:
    run_id: str
    label: str
    value: float | None
    reference: bool
    g: float
    rope_length: float
    # cargo height z (m, downward)
    z_min: float = np.nan
    z_max: float = np.nan
    z_amplitude: float = np.nan          # half the range
    z_period: float = np.nan             # dominant spectral period, s
    z_period_crossings: float = np.nan   # from zero crossings of z - mean, s
    # free swing (across the motion)
    free_angle: str = ""
    free_period: float = np.nan
    free_amplitude: float = np.nan       # mean per-half-cycle peak, rad
    free_amplitude_min: float = np.nan
    free_amplitude_max: float = np.nan
    free_modulation: float = np.nan      # (max - min)/(max + min) of the per-cycle peaks
    # forced swing (along the motion)
    forced_angle: str = ""
    forced_means: tuple = ()             # means over accelerate, cruise, decelerate, rad
    forced_peak_to_peak: float = np.nan
    forced_period: float = np.nan        # zero crossings within the accelerate and decelerate phases, s
    forced_period_fit: float = np.nan    # sine fit within the acceleration phase, s
    quasi_static: tuple = ()             # -a/g over accelerate and decelerate, rad
    # rope 1 against rope 2
    theta_x_difference: float = np.nan   # max |thetaX1 - thetaX2| / max |thetaX1|
    theta_y_difference: float = np.nan
    theta_x_difference_abs: float = np.nan
    theta_y_difference_abs: float = np.nan
    # against the reference run
    along: str = ""
    along_deviation_rms: float = np.nan
    along_deviation_max: float = np.nan
    along_deviation_mean: float = np.nan
    along_deviation_crossings: int = 0
    theta_deviation: dict = field(default_factory=dict)  # angle -> rms(dev)/rms(ref - mean)


def _relative_rms(d, ref):
    s = A.rms(ref - np.mean(ref))
    return A.rms(d) / s if s > 0 else float("nan")


def measure(scenario, results: dict) -> dict[str, RunMetrics]:
    """Measure every run of the scenario present in results (run id -> structured array)."""
    motion = scenario.motion
    phases = drive_phases(scenario) if motion in FREE_FORCED else None
    ref_run = scenario.reference
    ref = results.get(ref_run.id) if ref_run is not None else None
    out = {}
    for run in scenario.runs:
        if run.id not in results:
            continue
        r = results[run.id]
        p = run.parameters()
        m = RunMetrics(run.id, run.label, run.value, run.reference, p.g, p.l1)
        t = r["time"]
        z = r["cargo.z"]
        m.z_min, m.z_max = float(z.min()), float(z.max())
        m.z_amplitude = A.half_range(z)
        m.z_period = A.dominant_period(t, z)
        m.z_period_crossings = A.crossing_period(t, z)

        for ax in ("X", "Y"):
            a1, a2 = r[f"rope1.theta{ax}"], r[f"rope2.theta{ax}"]
            d = float(np.abs(a1 - a2).max())
            peak = float(np.abs(a1).max())
            setattr(m, f"theta_{ax.lower()}_difference_abs", d)
            setattr(m, f"theta_{ax.lower()}_difference", d / peak if peak > 0 else 0.0)

        if motion in FREE_FORCED:
            free, forced = FREE_FORCED[motion]
            m.free_angle, m.forced_angle = free, forced
            x = r[f"rope1.{free}"]
            c = A.cycles(t, x, 0.0)
            m.free_period = A.crossing_period(t, x, 0.0)
            m.free_amplitude, m.free_amplitude_min, m.free_amplitude_max = c.mean, c.min, c.max
            m.free_modulation = c.modulation
            y = r[f"rope1.{forced}"]
            m.forced_peak_to_peak = float(np.ptp(y))
            if phases is not None:
                m.forced_means = tuple(A.phase_means(t, y, phases.windows))
                m.quasi_static = (-phases.a_accelerate / p.g, -phases.a_decelerate / p.g)
                # the forced swing restarts from the drive's jerk at the start of the
                # acceleration and of the deceleration: its period from the zero crossings
                # about the phase mean, in both phases, averaged; and, as a second estimate, a
                # sine fit over the acceleration phase (which starts from rest)
                periods = [A.crossing_period(*A.window(t, y, *w))
                           for w in (phases.accelerate, phases.decelerate)]
                m.forced_period = float(np.nanmean(periods)) if np.isfinite(periods).any() else np.nan
                guess = 2 * np.pi * np.sqrt(p.l1 / p.g)
                m.forced_period_fit = A.sine_fit(*A.window(t, y, *phases.accelerate),
                                                 period_guess=guess)[0]
            if ref is not None and not run.reference:
                m.along = ALONG[motion]
                d = r[m.along] - ref[m.along]
                m.along_deviation_rms = A.rms(d)
                m.along_deviation_max = float(np.abs(d).max())
                m.along_deviation_mean = float(np.mean(d))
                m.along_deviation_crossings = int(len(A.crossings(t, d)))
                m.theta_deviation = {ang: _relative_rms(r[f"rope1.{ang}"] - ref[f"rope1.{ang}"],
                                                        ref[f"rope1.{ang}"])
                                     for ang in ("thetaX", "thetaY")}
        out[run.id] = m
    return out
