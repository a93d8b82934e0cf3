"""Summary metrics of one run of a sweep, from its time series (fmpy's structured array).

The swing of a rope is its angle from the vertical, acos(cos thetaX cos thetaY) (the rope's
direction is e = (sin thetaX cos thetaY, sin thetaY, cos thetaX cos thetaY), README "The
model"). "Residual" is the largest value after every drive has come to rest (NaN if the run
ends before). Girder deflections are the largest magnitude among mid-span and the points
under the two trolleys. The swing period is measured where the swing is free, after every
drive has come to rest: a sine fit (the paper analysis' estimator, ``analysis.sine_fit``)
of rope 1's angle in the plane it swings most in there (thetaX or thetaY, by
peak-to-peak), NaN if the run leaves less than two periods of free swing (a driven swing's
spectrum mixes the drive's own frequencies into the peak); the bounce period the
highest spectral peak of rope 1's tension above 2.5 times the swing frequency (NaN for the
swing period if rope 1 does not swing, and then any frequency for the bounce) (the swing
itself varies the tension at twice its frequency), NaN for a rigid crane (no girder and no
rope modes). The tension, not the cargo height: from a start at equilibrium the bounce
barely moves the cargo, whose height then follows the swing and the cargo's slow pendulum
modes. Under a hard girder travel the tension's strongest line can instead be the
horizontal girder vibration seen through the swinging rope (at its frequency plus or minus
the swing's): the metric is the dominant vertical period of the run, which is the bounce
mode's when the bounce is excited. Peaks are local maxima of the spectrum (a band edge is
never taken for a peak).
"""
from __future__ import annotations

import numpy as np

from ..common.analysis import crossing_period, sine_fit, spectrum

# name -> (unit, description)
METRICS = {
    "swing1_max": ("rad", "largest swing angle of rope 1 from the vertical"),
    "swing2_max": ("rad", "largest swing angle of rope 2 from the vertical"),
    "swing1_residual": ("rad", "largest swing angle of rope 1 after the drives have stopped"),
    "swing2_residual": ("rad", "largest swing angle of rope 2 after the drives have stopped"),
    "girder_w_max": ("m", "largest vertical girder deflection |w| (mid-span, under the trolleys)"),
    "girder_v_max": ("m", "largest horizontal girder deflection |v| (mid-span, under the trolleys)"),
    "tension_max": ("N", "largest rope tension at a trolley, either rope"),
    "pitch_max": ("rad", "largest cargo pitch |pitch|"),
    "swing_period": ("s", "swing period of rope 1 after the drives have stopped"),
    "bounce_period": ("s", "dominant vertical (bounce) period: rope 1's tension"),
    "constraint_residual_max": ("m", "largest lug-distance constraint residual | |p2 - p1| - d |"),
}
BOUNCE_ABOVE_SWING = 2.5
NO_SWING = 1e-9   # rad, peak-to-peak: below it the swing period is NaN
FREE_PERIODS = 2.0   # periods of free swing the swing period needs


def free_swing_period(t, angle, free) -> float:
    """Period (s) of the swing where it is free (``free``: a mask of t): a sine fit of the
    angle (rad) there, started from the period of its crossings of the mean (with
    hysteresis, so that a small faster vibration on the swing makes none); NaN without a
    swing or with less than FREE_PERIODS periods free."""
    tf, x = t[free], angle[free]
    if len(tf) < 8 or np.ptp(x) <= NO_SWING:
        return float("nan")
    guess = crossing_period(tf, x)
    if not np.isfinite(guess) or tf[-1] - tf[0] < FREE_PERIODS * guess:
        return float("nan")
    period, _, _ = sine_fit(tf, x, guess)
    return period


def swing(result, rope: int) -> np.ndarray:
    """Angle of rope 1 or 2 from the vertical (rad)."""
    return np.arccos(np.clip(np.cos(result[f"rope{rope}.thetaX"]) *
                             np.cos(result[f"rope{rope}.thetaY"]), -1.0, 1.0))


def peak_period(t, x, f_min: float = 0.0) -> float:
    """Period (s) of the highest local maximum of x's amplitude spectrum above f_min (Hz),
    refined by a parabola through the log amplitudes; NaN without a peak."""
    f, a = spectrum(t, x)
    k = np.flatnonzero((f[1:-1] > f_min) & (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
    if not len(k) or not a[k].max() > 0:
        return float("nan")
    k = k[np.argmax(a[k])]
    l0, l1, l2 = np.log(np.maximum(a[k - 1:k + 2], 1e-300))
    den = l0 - 2 * l1 + l2
    fk = f[k] + (0.5 * (l0 - l2) / den * (f[1] - f[0]) if den != 0 else 0.0)
    return float(1.0 / fk)


def _max_abs(result, names) -> float:
    return float(max(np.max(np.abs(result[n])) for n in names))


def measure(result, t_rest: float, elastic: bool) -> dict:
    """Every metric of METRICS for one run.

    result: structured array with 'time' and the FMU's outputs; t_rest: time (s) from which
    every drive is at rest; elastic: whether the crane has girder or rope modes."""
    t = result["time"]
    out = {}
    rest = t >= t_rest - 1e-9
    for k in (1, 2):
        s = swing(result, k)
        out[f"swing{k}_max"] = float(s.max())
        out[f"swing{k}_residual"] = float(s[rest].max()) if rest.any() else float("nan")
    out["girder_w_max"] = _max_abs(result, ("girder.wMid", "girder.w1", "girder.w2"))
    out["girder_v_max"] = _max_abs(result, ("girder.vMid", "girder.v1", "girder.v2"))
    out["tension_max"] = float(max(result["rope1.tension"].max(), result["rope2.tension"].max()))
    out["pitch_max"] = _max_abs(result, ("cargo.pitch",))
    ax = max(("thetaX", "thetaY"), key=lambda a: np.ptp(result[f"rope1.{a}"][rest]) if rest.any() else 0)
    period = free_swing_period(t, result[f"rope1.{ax}"], rest)
    out["swing_period"] = period
    if elastic:
        f_min = BOUNCE_ABOVE_SWING / period if np.isfinite(period) else 0.0
        out["bounce_period"] = peak_period(t, result["rope1.tension"], f_min=f_min)
    else:
        out["bounce_period"] = float("nan")
    out["constraint_residual_max"] = _max_abs(result, ("constraintResidual",))
    return out
