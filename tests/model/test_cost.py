"""Cost that follows the dynamics, not the communication grid (issue 19, items 1-2).

While the inputs are held, the explicit method keeps its own step across communication
points and serves each point from its dense output; an input change restarts the
integration exactly at the point. Checked here through the core's counters (never by
timing) and against tight reference runs.
"""
import math

import numpy as np
import pytest

from crane import OUTPUT_NAMES, CraneModel, Parameters, simulate

A = 0.133 / 15.0
T_END = 6.0
BASE = Parameters()
MOVING = Parameters(theta_x1=0.05, theta_x2=0.05, theta_y1=0.02, theta_y2=0.02,
                    equilibrium=False)


def held(t):
    """m/s2: girder and trolleys, piecewise constant with corners on the 10-ms grid"""
    return (A, 0.02, 0.01) if t < 2.0 else (0.0, -0.01, 0.0) if t < 4.0 else (-A, 0.0, 0.0)


def changing(t):
    """as held, with a ripple: new inputs at every point, as in a closed loop"""
    a = held(t)
    return (a[0] + 1e-3 * math.sin(7.0 * t), a[1], a[2])


def run(params, dt, accel, t_end=T_END, **solver):
    """(outputs every 10 ms, counters) of a run with communication step dt"""
    model = CraneModel(params, **solver)
    steps = round(t_end / dt)
    every = round(0.01 / dt)
    rows = [model.outputs()]
    for k in range(steps):
        model.advance((k + 1) * dt, accel(k * dt))
        if (k + 1) % every == 0:
            rows.append(model.outputs())
    return np.array(rows), model.stats


def worst(got, ref):
    """largest difference of any output, relative to its range over the run"""
    out = 0.0
    for i, name in enumerate(OUTPUT_NAMES):
        if name == "constraintResidual":
            continue
        span = np.ptp(ref[:, i])
        if span > 0:
            out = max(out, np.abs(got[:, i] - ref[:, i]).max() / span)
    return out


@pytest.fixture(scope="module")
def reference():
    """rtol 1e-11 at 10 ms for the held inputs (their corners are on that grid) and at
    1 ms for the changing ones (they change at every millisecond)"""
    return {"held": run(MOVING, 0.01, held, rtol=1e-11, atol=1e-13)[0],
            "changing": run(MOVING, 0.001, changing, rtol=1e-11, atol=1e-13)[0]}


@pytest.mark.parametrize("inputs", ["held", "changing"])
def test_one_millisecond_steps_match_a_tight_reference(reference, inputs):
    got, _ = run(MOVING, 0.001, held if inputs == "held" else changing)
    err = worst(got, reference[inputs])
    print(f"1 ms, inputs {inputs}: largest difference {err:.2e} of an output's range")
    assert err < 1e-6


def test_ten_and_one_millisecond_steps_agree_to_the_tolerance():
    coarse, _ = run(MOVING, 0.01, held)
    fine, _ = run(MOVING, 0.001, held)
    err = worst(fine, coarse)
    print(f"10 ms vs 1 ms: largest difference {err:.2e} of an output's range")
    assert err < 1e-6


def test_evaluations_per_second_do_not_follow_the_communication_step():
    _, coarse = run(BASE, 0.01, held)
    _, fine = run(BASE, 0.001, held)
    ratio = fine["nfev"] / coarse["nfev"]
    print(f"evaluations: 10 ms {coarse['nfev']}, 1 ms {fine['nfev']} (ratio {ratio:.3f})")
    assert ratio <= 1.5
    assert fine["nstep"] < 0.2 * round(T_END / 0.001)   # far fewer steps than points


def test_inputs_changed_at_every_point_cost_no_more_than_one_step_each():
    """a closed loop never gains from crossing a point, so it must not pay for it: one
    step per point, at most DOP853's 12 evaluations and one at the restart (the cost
    before crossing existed); at 1 ms a lower-order pair's single step covers the point"""
    dt = 0.001
    points = round(T_END / dt)
    _, stats = run(BASE, dt, changing)
    print(f"inputs changed at every point: {stats['nfev'] / points:.2f} evaluations a point")
    assert stats["nstep"] == points
    assert stats["nfev"] <= 13 * points + 2
    assert stats["nfev"] <= 7 * points   # Dormand-Prince 5(4) or cheaper (item 2)


def test_inputs_changed_at_every_other_point_cost_no_more_than_before():
    """a crossing lost at the next point makes the next ones wait for more held points:
    the work stays that of one step per point"""
    dt = 0.001
    points = round(T_END / dt)

    def alternating(t):
        k = round(t / dt) // 2
        return (A * (1 + 0.01 * (k % 2)), 0.0, 0.0)

    _, stats = run(BASE, dt, alternating)
    assert stats["nfev"] <= 12.5 * points * 1.01


def test_restored_state_between_internal_steps_repeats_bit_for_bit():
    model = CraneModel(MOVING)
    dt = 0.001
    for k in range(137):
        model.advance((k + 1) * dt, held(k * dt))
    saved = model.get_state()
    first = []
    for k in range(137, 400):
        model.advance((k + 1) * dt, held(k * dt) if k < 300 else changing(k * dt))
        first.append(model.outputs())
    model.set_state(saved)
    again = []
    for k in range(137, 400):
        model.advance((k + 1) * dt, held(k * dt) if k < 300 else changing(k * dt))
        again.append(model.outputs())
    assert np.array_equal(np.array(first), np.array(again))
    assert model.stats["nstep"] < 400


def test_simulate_at_ten_milliseconds_matches_a_tight_reference():
    """the paper's runs (10-ms steps, held inputs) stay as accurate as they were"""
    got = simulate(MOVING, 2.0, 0.01, held)
    ref = simulate(MOVING, 2.0, 0.01, held, rtol=1e-12, atol=1e-14)
    for name in OUTPUT_NAMES:
        if name == "constraintResidual" or np.ptp(ref[name]) == 0:
            continue
        err = np.abs(got[name] - ref[name]).max() / np.ptp(ref[name])
        assert err < 1e-6, name
    assert np.abs(got["constraintResidual"]).max() < 1e-9


STEEL = Parameters(theta_x1=0.05, theta_x2=0.05, EA1=1e9, EA2=1e9)   # the stiff method's


def test_the_stiff_method_crosses_points_where_its_step_spans_several():
    """the lab crane with steel ropes (RADAU5, its own step ~10 ms): at 1-ms points with
    held inputs it keeps its step and serves the points from its collocation polynomial;
    against the explicit method at rtol 1e-10 as closely as at 10 ms"""
    from crane import Equations
    assert Equations(STEEL).solver()["method"] == "stiff"
    t_end = 1.0
    ref, _ = run(STEEL.replace(solver_method=1, max_steps=10**9), 0.01, held, t_end,
                 rtol=1e-10, atol=1e-12)
    coarse, c_stats = run(STEEL, 0.01, held, t_end)
    fine, f_stats = run(STEEL, 0.001, held, t_end)
    print(f"steel rope, steps: 10 ms {c_stats['nstep']}, 1 ms {f_stats['nstep']}; "
          f"evaluations {c_stats['nfev']}, {f_stats['nfev']}")
    assert f_stats["nstep"] < 0.2 * round(t_end / 0.001)
    assert f_stats["nfev"] < 0.5 * 4 * round(t_end / 0.001)   # clipped: ~4 a point
    angles = [OUTPUT_NAMES.index(f"rope{r}.theta{a}") for r in (1, 2) for a in "XY"]
    for got in (coarse, fine):
        assert np.abs(got[:, angles] - ref[:, angles]).max() < 2.1e-9
    z = OUTPUT_NAMES.index("cargo.z")
    assert np.abs(fine[:, z] - ref[:, z]).max() < 3e-9


def test_restored_stiff_state_between_internal_steps_repeats_bit_for_bit():
    model = CraneModel(STEEL)
    dt = 0.001
    for k in range(23):
        model.advance((k + 1) * dt, held(k * dt))
    saved = model.get_state()
    first = []
    for k in range(23, 120):
        model.advance((k + 1) * dt, held(k * dt) if k < 90 else changing(k * dt))
        first.append(model.outputs())
    model.set_state(saved)
    again = []
    for k in range(23, 120):
        model.advance((k + 1) * dt, held(k * dt) if k < 90 else changing(k * dt))
        again.append(model.outputs())
    assert np.array_equal(np.array(first), np.array(again))


def run_with_times(times, accel, params=MOVING):
    """outputs after each step to the given communication times (s)"""
    model = CraneModel(params)
    rows, t = [], 0.0
    for t_next in times:
        model.advance(t_next, accel(t))
        rows.append(model.outputs())
        t = t_next
    return np.array(rows)


@pytest.mark.parametrize("params", [MOVING, STEEL], ids=["explicit", "stiff"])
@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_times_a_few_ulp_apart_give_the_same_bits(params, dt):
    """Importers compute the same communication times differently (k h, t += h, the
    difference of two nanosecond counts); the steps across held points follow the exact
    times, so the core rounds them to whole nanoseconds: the same bits for each."""
    n = round(3.0 / dt)
    by_product = [(k + 1) * dt for k in range(n)]
    by_sum = list(np.cumsum(np.full(n, dt)))
    assert by_product != by_sum                  # they do differ in the last bits
    accel = lambda t: held(round(t / dt) * dt)   # the same inputs at the same point
    a = run_with_times(by_product, accel, params)
    b = run_with_times(by_sum, accel, params)
    np.testing.assert_array_equal(a, b)


def test_an_input_moved_by_one_ulp_gives_the_same_bits():
    """fmpy's input interpolation (w0 a + (1 - w0) a) moves a held input by one unit in the
    last place at some points; the core counts that as held and integrates the held value
    itself, so that such an importer gets the bits of the exact inputs."""
    dt, n = 0.01, 300
    times = [(k + 1) * dt for k in range(n)]
    exact = lambda t: held(round(t / dt) * dt)
    wobbly = lambda t: tuple(math.nextafter(a, math.inf) if a and round(t / dt) % 3 == 1 else a
                             for a in exact(t))   # w0 0 + w1 0 is 0: zeros do not move
    assert wobbly(0.01) != exact(0.01)
    np.testing.assert_array_equal(run_with_times(times, exact), run_with_times(times, wobbly))
