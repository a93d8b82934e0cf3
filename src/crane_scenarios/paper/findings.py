"""The paper's findings (Yao et al. 2021, as summarised in the model's specification), each
as a measurable criterion on the runs of the scenarios it concerns: data that the report and
the tests read.

A finding names the scenarios it needs ("case1" ... "case6", "validation"); it is evaluated
when they were run, and reports the numbers behind its verdict. Its thresholds are its
``limits``, written once here (the same for like claims: "insensitive" / "little influence"
is always a spread below INSENSITIVE; "follows the accelerate-cruise-decelerate shape" is
always the phase test of ``follows_drive``); its ``criterion`` text is formatted from them.
``reproduced`` says whether this model reproduces the finding, and ``explanation`` why not
where it does not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable


INSENSITIVE = 0.05        # "insensitive", "little influence": relative spread below 5 %
CONSTANT_AMPLITUDE = 0.05  # "constant amplitude": envelope modulation below 5 %
CHANGED_AMPLITUDE = 0.05  # "changes the amplitude": at least 5 %
CHANGED_PERIOD = 0.01     # "changes the period": at least 1 % (a phase shift of ~60 deg in 60 s)
PENDULUM = 0.01           # validation: within 1 % of 2 pi sqrt(l/g)
SAME_ANGLE = 0.05         # rope 1 and rope 2 "the same": max difference below 5 % of the peak
MODULATED = 2.0           # "EA = 2.8e2 modulates": modulation at least twice the stiff one's
VERY_SMALL = 0.2          # "very small": at most a fifth of the matching girder-travel case
# "follows the accelerate-cruise-decelerate shape": the phase means of the forced swing
SHAPE = {"low": 0.5, "high": 1.5,   # accelerating / decelerating: this share of -a/g
         "cruise": 0.25}            # cruising: within this share of |-a/g| around zero


class NotEvaluated(Exception):
    """A scenario the finding needs was not run, or does not have the expected form."""


@dataclass
class Result:
    holds: bool | None                 # None: not evaluated
    lines: list[str]                   # the measured numbers, markdown
    values: dict = field(default_factory=dict)
    note: str = ""                     # why it was not evaluated


@dataclass(frozen=True)
class Finding:
    id: str
    group: str
    claim: str
    criterion: str                     # formatted with limits (str.format)
    scenarios: tuple[str, ...]
    evaluate: Callable                 # evaluate(measured, limits) -> (holds, lines, values)
    limits: dict = field(default_factory=dict)   # the criterion's thresholds
    reproduced: bool = True            # False: this model does not reproduce it (see explanation)
    explanation: str = ""              # why the model does not reproduce it
    paper: str = ""                    # what the paper reports in numbers, for scale

    @property
    def criterion_text(self) -> str:
        return self.criterion.format(**self.limits)

    def run(self, measured: dict) -> Result:
        missing = [s for s in self.scenarios if s not in measured]
        if missing:
            return Result(None, [], note=f"needs scenario(s) {', '.join(missing)}, not run")
        try:
            holds, lines, values = self.evaluate(measured, self.limits)
        except NotEvaluated as e:
            return Result(None, [], note=str(e))
        return Result(bool(holds), lines, values)


# --------------------------------------------------------------------------- helpers

def _variants(measured, name, motion=None):
    scenario, metrics = measured[name]
    if motion and scenario.motion != motion:
        raise NotEvaluated(f"{name} is not a {'girder-travel' if motion == 'girder' else 'trolley-traverse'} scenario")
    vs = [metrics[r.id] for r in scenario.variants if r.id in metrics]
    if len(vs) < 2:
        raise NotEvaluated(f"{name} has fewer than two variants")
    return sorted(vs, key=lambda m: m.value)


def _reference(measured, name):
    scenario, metrics = measured[name]
    if scenario.reference is None or scenario.reference.id not in metrics:
        raise NotEvaluated(f"{name} has no reference (inelastic) run")
    return metrics[scenario.reference.id]


def spread(xs) -> float:
    """Relative spread (max - min) / min |x| of the values."""
    xs = list(xs)
    return (max(xs) - min(xs)) / min(abs(x) for x in xs)


def _rel(a, b):
    return (a - b) / b


def _mm(x):
    return f"{x * 1e3:.1f} mm"


def _pct(x):
    return f"{100 * x:.1f} %" if abs(x) >= 0.001 else f"{100 * x:.2g} %"


def follows_drive(m, limits=SHAPE) -> bool:
    """The accelerate-cruise-decelerate test of a forced swing: the phase means have the
    quasi-static angle's sign and lie within limits low..high of it while accelerating and
    decelerating, and within cruise of it around zero while cruising."""
    if not m.forced_means:
        raise NotEvaluated("the drive is not an accelerate-cruise-decelerate profile")
    acc, cru, dec = m.forced_means
    qa, qd = m.quasi_static
    return (limits["low"] <= acc / qa <= limits["high"] and limits["low"] <= dec / qd <= limits["high"]
            and abs(cru) <= limits["cruise"] * max(abs(qa), abs(qd)))


def _shape(m, limits):
    ok = follows_drive(m, limits)
    acc, cru, dec = m.forced_means
    qa, qd = m.quasi_static
    text = (f"{m.label}: mean θ{m.forced_angle[-1].lower()} {acc:+.2e} / {cru:+.2e} / {dec:+.2e} rad "
            f"over accelerate / cruise / decelerate, against the quasi-static −a/g = "
            f"{qa:+.2e} / 0 / {qd:+.2e} rad ({acc / qa:.0%}, |cruise| {abs(cru) / abs(qa):.0%}, "
            f"{dec / qd:.0%})")
    return ok, text


def _monotonic_increasing(xs):
    return all(b > a for a, b in zip(xs, xs[1:]))


def _z_trend(name, motion, direction, what):
    """z period and amplitude both grow as the value moves in `direction` (-1: decreasing)."""
    return lambda measured, limits: _z_trend_of(measured, name, motion, direction, what)


def _z_trend_of(measured, name, motion, direction, what):
    vs = _variants(measured, name, motion)
    if direction < 0:
        vs = vs[::-1]
    periods = [m.z_period for m in vs]
    amps = [m.z_amplitude for m in vs]
    ok = _monotonic_increasing(periods) and _monotonic_increasing(amps)
    lines = [f"{m.label}: z between {m.z_min:.4f} and {m.z_max:.4f} m, amplitude (half range) "
             f"{_mm(m.z_amplitude)}, dominant period {m.z_period:.4f} s (zero crossings "
             f"{m.z_period_crossings:.4f} s)" for m in vs]
    lines.append(f"as {what}: periods {' → '.join(f'{p:.3f}' for p in periods)} s, amplitudes "
                 f"{' → '.join(f'{a * 1e3:.1f}' for a in amps)} mm")
    for a, b in zip(vs, vs[1:]):
        dT = b.z_period - a.z_period
        if dT > 0:
            lines.append(f"{a.label} → {b.label}: period {dT / a.z_period:+.1%}; the two z curves "
                         f"come into opposite phase after about {a.z_period * b.z_period / (2 * dT):.0f} s")
    return ok, lines, {"periods": periods, "amplitudes": amps}


# --------------------------------------------------------------------------- findings

def _f_oscillates_about_inelastic(measured, lim):
    lines, ok, values = [], True, {}
    for name in ("case1", "case3", "case5"):
        for m in _variants(measured, name, "girder"):
            good = (m.along_deviation_crossings >= lim["crossings"]
                    and abs(m.along_deviation_mean) <= lim["mean"] * m.along_deviation_rms)
            ok &= good
            values[f"{name}/{m.run_id}"] = (m.along_deviation_crossings, m.along_deviation_mean,
                                           m.along_deviation_rms)
            lines.append(f"{name}, {m.label}: y − y_inelastic crosses zero "
                         f"{m.along_deviation_crossings} times, max {_mm(m.along_deviation_max)}, "
                         f"rms {_mm(m.along_deviation_rms)}, mean {m.along_deviation_mean * 1e3:+.3f} mm")
    return ok, lines, values


def _f_free_swing_constant(measured, lim):
    lines, ok, values = [], True, {}
    for name in ("case1", "case3"):
        stiff = _variants(measured, name, "girder")[-1]
        ref = _reference(measured, name)
        good = stiff.free_modulation < lim["modulation"]
        ok &= good
        values[name] = stiff.free_modulation
        lines.append(f"{name}, {stiff.label}: θx peaks between {stiff.free_amplitude_min:.4f} and "
                     f"{stiff.free_amplitude_max:.4f} rad (modulation {_pct(stiff.free_modulation)}), "
                     f"period {stiff.free_period:.4f} s (inelastic {ref.free_period:.4f} s)")
    return ok, lines, values


def _f_forced_shape(names, motion, which):
    def evaluate(measured, lim):
        lines, ok, values = [], True, {}
        for name in names:
            vs = _variants(measured, name, motion)
            for m in (vs[-1:] if which == "stiff" else vs):
                good, text = _shape(m, lim)
                ok &= good
                values[f"{name}/{m.run_id}"] = m.forced_means
                lines.append(f"{name}, {text}")
        return ok, lines, values
    return evaluate


def _f_modulation_ea(measured, lim):
    vs = _variants(measured, "case1", "girder")
    soft, stiff = vs[0], vs[-1]
    ok = soft.free_modulation >= lim["factor"] * stiff.free_modulation and soft.free_modulation >= lim["modulation"]
    lines = [f"{m.label}: θx envelope modulation {_pct(m.free_modulation)} (peaks "
             f"{m.free_amplitude_min:.4f}–{m.free_amplitude_max:.4f} rad)" for m in vs]
    if "case3" in measured:
        lines.append("for comparison, case 3 (girder stiffness): " + ", ".join(
            f"{m.label}: {_pct(m.free_modulation)}" for m in _variants(measured, "case3", "girder")))
    return ok, lines, {"modulation": [m.free_modulation for m in vs]}


def _f_ei_changes_swing(measured, lim):
    vs = _variants(measured, "case3", "girder")
    soft, stiff = vs[0], vs[-1]
    d = {
        "θx amplitude": _rel(soft.free_amplitude, stiff.free_amplitude),
        "θx period": _rel(soft.free_period, stiff.free_period),
        "θy peak-to-peak": _rel(soft.forced_peak_to_peak, stiff.forced_peak_to_peak),
        "θy period": _rel(soft.forced_period, stiff.forced_period),
    }
    ok = (abs(d["θx amplitude"]) >= lim["amplitude"] and abs(d["θx period"]) >= lim["period"]
          and abs(d["θy peak-to-peak"]) >= lim["amplitude"] and abs(d["θy period"]) >= lim["period"])
    lines = [f"{m.label}: θx amplitude {m.free_amplitude:.4f} rad, period {m.free_period:.4f} s; "
             f"θy peak-to-peak {m.forced_peak_to_peak:.3e} rad, period {m.forced_period:.4f} s "
             f"(sine fit over the acceleration: {m.forced_period_fit:.4f} s)"
             for m in vs]
    lines.append(f"{soft.label} against {stiff.label}: " + ", ".join(f"{k} {v:+.1%}" for k, v in d.items())
                 + f" (by the sine fit {_rel(soft.forced_period_fit, stiff.forced_period_fit):+.1%})")
    return ok, lines, d


def _f_mp_insensitive(measured, lim):
    vs = _variants(measured, "case5", "girder")
    sa = spread(m.free_amplitude for m in vs)
    sp = spread(m.free_period for m in vs)
    ok = sa < lim["spread"] and sp < lim["spread"]
    lines = [f"{m.label}: θx amplitude {m.free_amplitude:.4f} rad, period {m.free_period:.4f} s"
             for m in vs]
    lines.append(f"spread over Mp: amplitude {_pct(sa)}, period {_pct(sp)}")
    return ok, lines, {"amplitude_spread": sa, "period_spread": sp}


def _match(measured, girder_name, traverse_name):
    g = _variants(measured, girder_name, "girder")
    t = _variants(measured, traverse_name, "trolleys")
    if len(g) != len(t):
        raise NotEvaluated(f"{girder_name} and {traverse_name} have different numbers of variants")
    return list(zip(g, t))


def _f_less_in_traverse(measured, lim):
    lines, ok, values = [], True, {}
    free_note = []
    for gn, tn in (("case1", "case2"), ("case3", "case4"), ("case5", "case6")):
        for g, t in _match(measured, gn, tn):
            dg, dt = g.theta_deviation["thetaX"], t.theta_deviation["thetaX"]
            good = dt < dg and t.z_amplitude < g.z_amplitude
            ok &= good
            values[f"{gn}/{g.run_id}"] = (dg, dt, g.z_amplitude, t.z_amplitude)
            lines.append(f"{g.label}: θx deviation from the inelastic run (rms, relative) "
                         f"{_pct(dt)} in {tn} against {_pct(dg)} in {gn}; z amplitude "
                         f"{_mm(t.z_amplitude)} against {_mm(g.z_amplitude)}")
            free_note.append(f"{g.label}: {_pct(t.theta_deviation['thetaY'])} ({tn}) against "
                             f"{_pct(g.theta_deviation['thetaX'])} ({gn})")
    lines.append("not part of the verdict, and mostly pointing the other way: the free swing "
                 "across the motion (θy in the traverse, θx in girder travel) deviates from the "
                 "inelastic run (relative rms) by " + "; ".join(free_note))
    return ok, lines, values


def swing_spreads(vs) -> tuple[float, float, float]:
    """Spreads of the free swing's amplitude and period and the forced swing's peak-to-peak
    over the variants vs."""
    return (spread(m.free_amplitude for m in vs), spread(m.free_period for m in vs),
            spread(m.forced_peak_to_peak for m in vs))


def _f_little_influence(name, what):
    def evaluate(measured, lim):
        vs = _variants(measured, name, "trolleys")
        s = dict(zip(("θy (free) amplitude", "θy (free) period", "θx (forced) peak-to-peak"),
                     swing_spreads(vs)))
        ok = all(v < lim["spread"] for v in s.values())
        lines = [f"{m.label}: θy amplitude {m.free_amplitude:.4f} rad, period {m.free_period:.4f} s; "
                 f"θx peak-to-peak {m.forced_peak_to_peak:.3e} rad, phase means "
                 + " / ".join(f"{x:+.2e}" for x in m.forced_means) + " rad" for m in vs]
        lines.append(f"spread over {what}: " + ", ".join(f"{k} {_pct(v)}" for k, v in s.items()))
        if all(m.theta_deviation for m in vs):
            lines.append("not part of the verdict — the waveforms' deviation from the inelastic run "
                         "(relative rms; phase drift and ripples count here, not in amplitude or "
                         "period): " + "; ".join(
                             f"{m.label}: θy {_pct(m.theta_deviation['thetaY'])}, θx "
                             f"{_pct(m.theta_deviation['thetaX'])}" for m in vs))
        pair = {"case4": "case3", "case6": "case5"}[name]
        if pair in measured:
            g = _variants(measured, pair, "girder")
            sa, sp, sf = swing_spreads(g)
            lines.append(f"for comparison, the same spreads in girder travel ({pair}): θx (free) "
                         f"amplitude {_pct(sa)}, period {_pct(sp)}, θy (forced) peak-to-peak {_pct(sf)}")
        return ok, lines, s
    return evaluate


def _f_case6_z_small(measured, lim):
    lines, ok, ratios = [], True, []
    for g, t in _match(measured, "case5", "case6"):
        ratio = t.z_amplitude / g.z_amplitude
        ratios.append(ratio)
        ok &= ratio <= lim["ratio"]
        lines.append(f"{t.label}: z amplitude {_mm(t.z_amplitude)} in case 6 (z between "
                     f"{t.z_min:.4f} and {t.z_max:.4f} m) against {_mm(g.z_amplitude)} in case 5: "
                     f"ratio {ratio:.2f}")
    return ok, lines, {"ratios": ratios}


def _f_validation_free(measured, lim):
    vs = _variants(measured, "validation", "girder")
    ok = all(m.free_modulation < lim["modulation"] for m in vs)
    lines = [f"{m.label}: θx peaks {m.free_amplitude_min:.4f}–{m.free_amplitude_max:.4f} rad, "
             f"modulation {_pct(m.free_modulation)}" for m in vs]
    return ok, lines, {"modulation": [m.free_modulation for m in vs]}


def _f_validation_pendulum(measured, lim):
    vs = _variants(measured, "validation", "girder")
    lines, errs = [], []
    for m in vs:
        simple = 2 * math.pi * math.sqrt(m.rope_length / m.g)
        e = _rel(m.free_period, simple)
        errs.append(e)
        lines.append(f"{m.label}: θx period {m.free_period:.4f} s (zero crossings), simple "
                     f"pendulum 2π√(l/g) = {simple:.4f} s, difference {e:+.2%}")
    periods = [m.free_period for m in vs]
    ok = _monotonic_increasing(periods) and all(abs(e) <= lim["pendulum"] for e in errs)
    return ok, lines, {"periods": periods, "errors": errs}


def _f_same_angles(names):
    def evaluate(measured, lim):
        lines, ok, values = [], True, {}
        for name in names:
            scenario, metrics = measured[name]
            worst_x = max((metrics[r.id] for r in scenario.runs if r.id in metrics),
                          key=lambda m: m.theta_x_difference)
            worst_y = max((metrics[r.id] for r in scenario.runs if r.id in metrics),
                          key=lambda m: m.theta_y_difference)
            good = worst_x.theta_x_difference < lim["difference"] and worst_y.theta_y_difference < lim["difference"]
            ok &= good
            values[name] = (worst_x.theta_x_difference, worst_y.theta_y_difference)
            lines.append(f"{name}: largest |θx1 − θx2| {worst_x.theta_x_difference_abs:.2e} rad "
                         f"= {_pct(worst_x.theta_x_difference)} of max |θx1| ({worst_x.label}); "
                         f"largest |θy1 − θy2| {worst_y.theta_y_difference_abs:.2e} rad = "
                         f"{_pct(worst_y.theta_y_difference)} of max |θy1| ({worst_y.label})")
        return ok, lines, values
    return evaluate


GT = "Girder travel (cases 1, 3, 5)"
TT = "Trolley traverse (cases 2, 4, 6)"
VA = "Validation (three rope lengths)"

FINDINGS: tuple[Finding, ...] = (
    Finding("G1", GT, "The cargo's motion along y oscillates about the inelastic (rigid) curve.",
            "for every variant, y − y_inelastic changes sign at least {crossings} times and its "
            "mean is within {mean:.0%} of its rms (it oscillates about zero rather than drifting).",
            ("case1", "case3", "case5"), _f_oscillates_about_inelastic,
            limits={"crossings": 10, "mean": 0.25}),
    Finding("G2", GT, "For stiff parameters θx is a free swing of constant amplitude.",
            "for the stiffest variant of cases 1 and 3 the per-cycle peaks of θx vary by less "
            "than {modulation:.0%} (modulation (max − min)/(max + min) < {modulation:.0%}).",
            ("case1", "case3"), _f_free_swing_constant,
            limits={"modulation": CONSTANT_AMPLITUDE}),
    Finding("G3", GT, "For stiff parameters θy follows the accelerate–cruise–decelerate shape of "
            "the drive.",
            "for the stiffest variant of cases 1 and 3, the mean θy over the acceleration and "
            "the deceleration phase has the sign of the quasi-static angle −a/g and lies within "
            "{low:.0%}–{high:.0%} of it, and over the cruise within ±{cruise:.0%} of it around zero.",
            ("case1", "case3"), _f_forced_shape(("case1", "case3"), "girder", "stiff"), limits=SHAPE),
    Finding("G4", GT, "Lowering the rope stiffness EA lengthens the period and raises the "
            "amplitude of the cargo's vertical (z) oscillation.",
            "in case 1, the dominant spectral period of z(t) and its half range both increase "
            "strictly as EA decreases.", ("case1",),
            _z_trend("case1", "girder", -1, "EA decreases"),
            paper="for EA = 2.8e4 N the cargo height stays between 3.50 and 3.62 m (3.65 m for "
            "2.8e3 N), and the 2.8e4 N and 2.8e3 N curves are in opposite phase at t = 10.5 s — "
            "a larger period difference between the two stiff ropes than this model gives."),
    Finding("G5", GT, "EA = 2.8e2 N modulates the amplitude of θx.",
            "in case 1, the θx envelope modulation at the smallest EA is at least {factor:g} times "
            "that at the largest EA, and at least {modulation:.0%}.", ("case1",), _f_modulation_ea,
            limits={"factor": MODULATED, "modulation": CONSTANT_AMPLITUDE}, reproduced=False,
            explanation="The θx envelope is modulated by about the same amount for every EA: "
            "the modulation comes from the girder's vertical oscillation (the undeformed start "
            "drops the girder, which then oscillates undamped), not from the rope. Case 3 shows "
            "it: there the modulation grows with the girder's softness and nearly vanishes for "
            "the stiffest girder."),
    Finding("G6", GT, "Lowering the girder stiffness EI lengthens the period and raises the "
            "amplitude of the cargo's vertical (z) oscillation.",
            "in case 3, the dominant spectral period of z(t) and its half range both increase "
            "strictly as EI decreases.", ("case3",),
            _z_trend("case3", "girder", -1, "EI decreases")),
    Finding("G7", GT, "EI = 1.5e3 N·m² changes both the amplitude and the period of θx and θy.",
            "in case 3, against the stiffest girder: the θx amplitude (mean cycle peak) and the "
            "θy peak-to-peak change by at least {amplitude:.0%}, the θx period (zero crossings) "
            "and the θy period (zero crossings within the acceleration and deceleration phases) "
            "by at least {period:.0%}.",
            ("case3",), _f_ei_changes_swing,
            limits={"amplitude": CHANGED_AMPLITUDE, "period": CHANGED_PERIOD}),
    Finding("G8", GT, "A heavier cargo lengthens the period and raises the amplitude of the "
            "vertical (z) oscillation.",
            "in case 5, the dominant spectral period of z(t) and its half range both increase "
            "strictly with Mp.", ("case5",),
            _z_trend("case5", "girder", +1, "Mp increases")),
    Finding("G9", GT, "θx is insensitive to the cargo mass Mp.",
            "in case 5, the θx amplitude (mean cycle peak) and period vary over the Mp values by "
            "less than {spread:.0%} ((max − min)/min).", ("case5",), _f_mp_insensitive,
            limits={"spread": INSENSITIVE}),
    Finding("T1", TT, "Elasticity matters less in trolley traverse than in girder travel (the two "
            "trolleys sit at different points of the girder, whose deflections partly cancel).",
            "for every variant, θx deviates less from the inelastic run (relative rms of the "
            "difference) in the traverse case than in the matching girder-travel case "
            "(2 against 1, 4 against 3, 6 against 5), and the z amplitude is smaller.",
            ("case1", "case2", "case3", "case4", "case5", "case6"), _f_less_in_traverse),
    Finding("T2", TT, "θx follows the accelerate–cruise–decelerate shape of the drive.",
            "for every variant of cases 2, 4 and 6, the phase test of G3 applied to θx.",
            ("case2", "case4", "case6"), _f_forced_shape(("case2", "case4", "case6"), "trolleys", "all"),
            limits=SHAPE),
    Finding("T3", TT, "The girder stiffness EI has little influence on the swing in trolley "
            "traverse.",
            "in case 4, the θy (free swing) amplitude and period and the θx (forced swing) "
            "peak-to-peak vary over the EI values by less than {spread:.0%} ((max − min)/min).",
            ("case4",), _f_little_influence("case4", "EI"), limits={"spread": INSENSITIVE},
            reproduced=False,
            explanation="It holds between EI = 4.5e4 and 4.5e3 N·m², not for EI = 1.5e3 N·m²: "
            "there the in-plane (forced) swing grows. The cause is the undeformed start: on the "
            "softest girder the drop sets up a large undamped vertical oscillation that differs "
            "under the two trolleys (they stand at different points of the span), and that "
            "difference tilts the rope pair in the x–z plane. In a separate run of the shipped "
            "case 4 from static equilibrium (state = \"equilibrium\" in [initial]), the "
            "EI = 1.5e3 N·m² variant's θx peak-to-peak came within 0.3 % of the stiff girder's. "
            "The free swing θy is little affected."),
    Finding("T4", TT, "The cargo mass Mp has little influence on the swing in trolley traverse.",
            "in case 6, the criterion of T3 over the Mp values.",
            ("case6",), _f_little_influence("case6", "Mp"), limits={"spread": INSENSITIVE}),
    Finding("T5", TT, "In case 6 the vertical (z) vibration of the cargo is very small.",
            "in case 6, the z amplitude (half range) is at most {ratio:g} times that in case 5 "
            "for the same Mp.", ("case5", "case6"), _f_case6_z_small,
            limits={"ratio": VERY_SMALL}, reproduced=False,
            explanation="The elastic coordinates start undeformed in the traverse cases too, so "
            "the girder and the ropes drop into their static deflection at t = 0 and the cargo "
            "oscillates vertically by several centimetres. The trolleys start near the support "
            "(x = 1.0 m and 3.5 m), where the girder is stiffer, so the oscillation is somewhat "
            "smaller than in case 5, but of the same order."),
    Finding("V1", VA, "θx is a free swing of constant amplitude for every rope length.",
            "the θx envelope modulation is below {modulation:.0%} for every rope length.",
            ("validation",), _f_validation_free, limits={"modulation": CONSTANT_AMPLITUDE}),
    Finding("V2", VA, "θy is a forced swing with the accelerate–cruise–decelerate shape.",
            "for every rope length, the phase test of G3 applied to θy.",
            ("validation",), _f_forced_shape(("validation",), "girder", "all"), limits=SHAPE),
    Finding("V3", VA, "The swing period grows with the rope length like a simple pendulum's.",
            "the θx period (zero crossings) increases with the rope length and lies within "
            "{pendulum:.0%} of 2π√(l/g) for every length.", ("validation",), _f_validation_pendulum,
            limits={"pendulum": PENDULUM}),
    Finding("S1", "Both ropes", "In girder travel θx1 = θx2 and θy1 = θy2 (the paper plots one "
            "curve for both ropes).",
            "in every run of cases 1, 3, 5 and the validation, max |θ1 − θ2| is below "
            "{difference:.0%} of max |θ1|, for θx and for θy.", ("case1", "case3", "case5", "validation"),
            _f_same_angles(("case1", "case3", "case5", "validation")), limits={"difference": SAME_ANGLE}),
    Finding("S2", "Both ropes", "In trolley traverse θx1 = θx2 and θy1 = θy2 as well.",
            "the criterion of S1 for every run of cases 2, 4 and 6.",
            ("case2", "case4", "case6"), _f_same_angles(("case2", "case4", "case6")),
            limits={"difference": SAME_ANGLE}, reproduced=False,
            explanation="In the traverse the two trolleys stand at different points of the span, "
            "so the girder deflects differently under them (vertically and horizontally, and the "
            "undeformed start sets both deflections oscillating): the two ropes are no longer "
            "parallel, and their angles differ by amounts that are visible against the small "
            "forced swing θx and, on the softest girder or with the heaviest cargo, against the "
            "free swing θy too. In girder travel the trolleys stand symmetrically about "
            "mid-span and the two ropes' angles agree to round-off; with the stiffest girder of "
            "case 4 the traverse differences fall below 1 %."),
)
BY_ID = {f.id: f for f in FINDINGS}


def evaluate(measured: dict) -> list[tuple[Finding, Result]]:
    """measured: scenario name -> (Scenario, {run id: RunMetrics})."""
    return [(f, f.run(measured)) for f in FINDINGS]
