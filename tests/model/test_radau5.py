"""The stiff integrator (fmu_src/core/radau5.c) on problems with known solutions,
through the small C harness tests/radau5/problems.c (compiled here with zig and the core's flags).

- a system of 20 undamped oscillators with the modes of a fixed-fixed spring chain and
  frequencies from 1 to 1e4 rad/s, forced at 0.5 rad/s: exact solution in closed form. An
  explicit method needs at least omega_max T / 4 = 25,000 steps for 10 s by stability alone.
- Van der Pol, eps = 1e-6 (mu = 1e3), y(0) = (2, 0), t = 2: the reference value of the Test
  Set for IVP Solvers (Mazzia and Magherini, problem VDPOL), y(2) = (1.706167732170483,
  -0.8928097010247975).
"""
import ctypes

import numpy as np
import pytest

from crane import native_build, toolchain
from support import ROOT

HERE = native_build.CORE_DIR
HARNESS = ROOT / "tests" / "radau5" / "problems.c"
TOO_MANY_STEPS = -1
VDP_REF = np.array([1.706167732170483, -0.8928097010247975])
D = ctypes.POINTER(ctypes.c_double)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    out = tmp_path_factory.mktemp("radau5") / "problems.so"
    toolchain.compile_shared(native_build.host_target(), [HARNESS, HERE / "radau5.c", HERE / "detmath.c", HERE / "linalg.c"], [HERE], out,
                             native_build.CFLAGS_PORTABLE)
    lib = ctypes.CDLL(str(out))
    lib.setup.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                          ctypes.c_double, ctypes.c_long]
    lib.advance.argtypes = [ctypes.c_void_p, D, D, ctypes.c_double]
    lib.chain_exact.argtypes = [ctypes.c_double, D]
    lib.counters.argtypes = [ctypes.c_void_p, D]
    return lib


class Run:
    """One problem in time: y, t and the integrator's state bytes."""

    def __init__(self, lib, which, second_order, rtol, y0, max_steps=10**6):
        self.lib = lib
        self.n = lib.setup(which, second_order, rtol, rtol, 0.0, max_steps)
        self.state = ctypes.create_string_buffer(lib.state_size())
        lib.reset(self.state)
        self.y = np.array(y0, dtype=float)
        self.t = ctypes.c_double(0.0)

    def advance(self, t_end):
        return self.lib.advance(self.state, ctypes.byref(self.t), self.y.ctypes.data_as(D), t_end)

    def counters(self):
        c = np.zeros(5)
        self.lib.counters(self.state, c.ctypes.data_as(D))
        return dict(zip(("accepted", "rejected", "nfev", "njac", "ndec"), c))


def chain_exact(lib, t):
    y = np.zeros(40)
    lib.chain_exact(t, y.ctypes.data_as(D))
    return y


@pytest.mark.parametrize("second_order", [0, 1])
@pytest.mark.parametrize("rtol, tol", [(1e-6, 1e-6), (1e-8, 1e-8)])
def test_oscillator_chain_exact_solution(lib, second_order, rtol, tol):
    lib.setup(0, 0, 1, 1, 0, 1)
    run = Run(lib, 0, second_order, rtol, chain_exact(lib, 0.0))
    assert run.advance(10.0) == 0
    exact = chain_exact(lib, 10.0)
    assert np.abs(run.y - exact).max() < tol * np.abs(exact).max() * 10
    assert run.counters()["accepted"] < 1000        # vs >= 25,000 for any explicit method


@pytest.mark.parametrize("second_order", [0, 1])
@pytest.mark.parametrize("rtol, tol", [(1e-6, 1e-7), (1e-8, 1e-9), (1e-10, 1e-11)])
def test_van_der_pol_reference(lib, second_order, rtol, tol):
    run = Run(lib, 1, second_order, rtol, [2.0, 0.0])
    assert run.advance(2.0) == 0
    assert np.all(np.abs(run.y - VDP_REF) <= tol * np.abs(VDP_REF))


def test_communication_points_land_exactly(lib):
    lib.setup(0, 1, 1, 1, 0, 1)
    run = Run(lib, 0, 1, 1e-8, chain_exact(lib, 0.0))
    for k in range(1, 1001):
        t_end = 0.01 * k
        assert run.advance(t_end) == 0
        assert run.t.value == t_end
    exact = chain_exact(lib, 10.0)
    assert np.abs(run.y - exact).max() < 1e-7 * np.abs(exact).max()


def test_step_budget_fails_and_leaves_y(lib):
    run = Run(lib, 1, 1, 1e-8, [2.0, 0.0], max_steps=20)
    y0 = run.y.copy()
    assert run.advance(2.0) == TOO_MANY_STEPS
    assert run.t.value == 0.0 and np.array_equal(run.y, y0)


def test_saved_state_repeats_bit_for_bit(lib):
    run = Run(lib, 1, 1, 1e-7, [2.0, 0.0])
    for k in range(1, 51):
        assert run.advance(0.02 * k) == 0
    saved = (run.state.raw, run.y.copy(), run.t.value)
    for k in range(51, 101):
        assert run.advance(0.02 * k) == 0
    first = run.y.copy()
    ctypes.memmove(run.state, saved[0], len(saved[0]))
    run.y[:] = saved[1]
    run.t.value = saved[2]
    for k in range(51, 101):
        assert run.advance(0.02 * k) == 0
    assert np.array_equal(run.y, first)
