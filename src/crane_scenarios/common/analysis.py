"""Measurements on time series: periods (zero crossings, spectra), cycle amplitudes, ranges.

Every function takes the time grid t (s) and a signal x sampled on it and returns plain
floats or arrays; nothing here knows about scenarios.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def window(t: np.ndarray, x: np.ndarray, t_from: float | None = None, t_to: float | None = None):
    """The samples with t_from <= t <= t_to."""
    m = np.ones(len(t), bool)
    if t_from is not None:
        m &= t >= t_from - 1e-9
    if t_to is not None:
        m &= t <= t_to + 1e-9
    return t[m], x[m]


def crossings(t: np.ndarray, x: np.ndarray, level: float = 0.0, direction: int = 0,
              hysteresis: float = 0.2) -> np.ndarray:
    """Times where x crosses level, linearly interpolated. direction +1: upward only,
    -1: downward only, 0: both.

    With hysteresis h > 0 a crossing counts only once the signal has gone beyond
    h * max|x - level| on the other side, so ripples riding on a slow oscillation near the
    level do not add crossings; the time reported is the last level crossing before that.
    """
    y = np.asarray(x, float) - level
    s = np.signbit(y)
    idx = np.flatnonzero(s[:-1] != s[1:])
    band = hysteresis * float(np.max(np.abs(y))) if len(y) else 0.0
    if band > 0 and len(idx):
        state = 0  # +1 above the band, -1 below, 0 not yet known
        keep = []
        last = None  # index of the latest raw crossing
        outside = np.flatnonzero(np.abs(y) > band)
        j = 0
        for k in outside:
            new = 1 if y[k] > 0 else -1
            # raw crossings before k
            while j < len(idx) and idx[j] < k:
                last = idx[j]
                j += 1
            if state and new != state and last is not None:
                keep.append(last)
            state = new
        idx = np.array(keep, dtype=int)
    if direction > 0:
        idx = idx[s[idx] & ~s[idx + 1]]
    elif direction < 0:
        idx = idx[~s[idx] & s[idx + 1]]
    y0, y1 = y[idx], y[idx + 1]
    frac = np.where(y1 != y0, y0 / (y0 - y1), 0.0)
    return t[idx] + frac * (t[idx + 1] - t[idx])


def crossing_period(t: np.ndarray, x: np.ndarray, level: float | None = None,
                    hysteresis: float = 0.2) -> float:
    """Mean period from the upward crossings of level (default: the signal's mean):
    (last - first) / (number of periods). NaN with fewer than two upward crossings."""
    lvl = float(np.mean(x)) if level is None else level
    up = crossings(t, x, lvl, +1, hysteresis)
    if len(up) < 2:
        return float("nan")
    return float((up[-1] - up[0]) / (len(up) - 1))


@dataclass(frozen=True)
class Cycles:
    """Per-half-cycle peak amplitudes |x - level| between consecutive crossings of level."""

    times: np.ndarray       # time of each peak, s
    amplitudes: np.ndarray  # peak |x - level|

    @property
    def mean(self) -> float:
        return float(np.mean(self.amplitudes)) if len(self.amplitudes) else float("nan")

    @property
    def min(self) -> float:
        return float(np.min(self.amplitudes)) if len(self.amplitudes) else float("nan")

    @property
    def max(self) -> float:
        return float(np.max(self.amplitudes)) if len(self.amplitudes) else float("nan")

    @property
    def modulation(self) -> float:
        """Envelope modulation depth (max - min) / (max + min): 0 for a constant amplitude."""
        if not len(self.amplitudes):
            return float("nan")
        return float((self.max - self.min) / (self.max + self.min))


def cycles(t: np.ndarray, x: np.ndarray, level: float = 0.0, hysteresis: float = 0.2) -> Cycles:
    """Peak amplitude of each complete half cycle (between two crossings of level, counted
    with hysteresis as in :func:`crossings`)."""
    c = crossings(t, x, level, 0, hysteresis)
    idx = np.searchsorted(t, c)
    times, amps = [], []
    y = np.abs(np.asarray(x, float) - level)
    for a, b in zip(idx[:-1], idx[1:]):
        if b - a < 1:
            continue
        k = a + int(np.argmax(y[a:b]))
        times.append(t[k])
        amps.append(y[k])
    return Cycles(np.array(times), np.array(amps))


def spectrum(t: np.ndarray, x: np.ndarray, pad: int = 8):
    """One-sided amplitude spectrum of x (mean and linear trend removed, Hann window,
    zero-padded pad times): (frequencies Hz, amplitudes)."""
    x = np.asarray(x, float)
    dt = float(t[1] - t[0])
    n = len(x)
    k = np.arange(n)
    x = x - np.polyval(np.polyfit(k, x, 1), k)
    w = np.hanning(n)
    nfft = 1 << int(np.ceil(np.log2(n * pad)))
    amp = np.abs(np.fft.rfft(x * w, nfft)) * 2 / w.sum()
    return np.fft.rfftfreq(nfft, dt), amp


def dominant_period(t: np.ndarray, x: np.ndarray, f_min: float = 0.0,
                    f_max: float | None = None) -> float:
    """Period (s) of the highest spectral peak of x between f_min and f_max (Hz), refined by
    parabolic interpolation of the log amplitude."""
    f, a = spectrum(t, x)
    m = f > max(f_min, 0.0)
    if f_max is not None:
        m &= f <= f_max
    idx = np.flatnonzero(m)
    if not len(idx):
        return float("nan")
    k = idx[int(np.argmax(a[idx]))]
    fk = f[k]
    if 0 < k < len(a) - 1 and a[k - 1] > 0 and a[k + 1] > 0:
        l0, l1, l2 = np.log(a[k - 1]), np.log(a[k]), np.log(a[k + 1])
        den = l0 - 2 * l1 + l2
        if den != 0:
            fk = f[k] + 0.5 * (l0 - l2) / den * (f[1] - f[0])
    return float(1.0 / fk) if fk > 0 else float("nan")


def half_range(x: np.ndarray) -> float:
    """Half the peak-to-peak range: the amplitude of an oscillation about its mid value."""
    return float((np.max(x) - np.min(x)) / 2)


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def phase_means(t: np.ndarray, x: np.ndarray, phases) -> list[float]:
    """Mean of x over each (t_from, t_to) interval."""
    return [float(np.mean(window(t, x, a, b)[1])) for a, b in phases]


def sine_fit(t: np.ndarray, x: np.ndarray, period_guess: float | None = None,
             spread: float = 0.3) -> tuple[float, float, float]:
    """Least-squares fit x ~ c + A cos(w t) + B sin(w t): returns (period s, amplitude
    sqrt(A^2 + B^2), offset c). The frequency is searched within +-spread of the guess (default:
    the spectral peak), the rest solved linearly; small ripples of other frequencies do not
    move the fit the way they move zero crossings."""
    from scipy.optimize import minimize_scalar

    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if period_guess is None:
        period_guess = dominant_period(t, x)
    if not np.isfinite(period_guess) or len(t) < 8:
        return float("nan"), float("nan"), float("nan")
    w0 = 2 * np.pi / period_guess
    tc = t - t[0]

    def solve(w):
        M = np.column_stack([np.ones_like(tc), np.cos(w * tc), np.sin(w * tc)])
        coef, *_ = np.linalg.lstsq(M, x, rcond=None)
        return coef, float(np.sum((M @ coef - x) ** 2))

    # coarse scan, then a bounded refinement around the best point
    ws = np.linspace(w0 * (1 - spread), w0 * (1 + spread), 61)
    errs = [solve(w)[1] for w in ws]
    k = int(np.argmin(errs))
    lo, hi = ws[max(k - 1, 0)], ws[min(k + 1, len(ws) - 1)]
    w = minimize_scalar(lambda w: solve(w)[1], bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-10}).x
    (c, a, b), _ = solve(w)
    return float(2 * np.pi / w), float(np.hypot(a, b)), float(c)
