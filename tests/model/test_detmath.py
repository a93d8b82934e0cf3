"""The core's own elementary functions (fmu_src/core/detmath.c: the same bits under every C
library and CPU) against the exact values (mpmath at 40 digits), in ulp: sin and cos within
1 ulp on the arguments the core meets (angles, k pi x / L, the quadrature's nodes, multiples
of pi/2 where cancellation is worst); measured at most: exp 3.5 ulp, log 2.1, atan2 1.6, asin
2.0 (fdlibm's atan; 20,000 random arguments), pow 34 (exp(y ln x) carries ln x's rounding; pow only sizes the integrators' steps)."""
import ctypes
import math

import mpmath
import numpy as np
import pytest

from crane import native_build, toolchain

HERE = native_build.CORE_DIR
mpmath.mp.dps = 40
rng = np.random.default_rng(7)


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    out = tmp_path_factory.mktemp("detmath") / "detmath.so"
    toolchain.compile_shared(native_build.host_target(), [HERE / "detmath.c"], [HERE], out,
                             native_build.CFLAGS_PORTABLE)
    lib = ctypes.CDLL(str(out))
    for name in ("crane_det_sin", "crane_det_cos", "crane_det_exp", "crane_det_log", "crane_det_asin"):
        getattr(lib, name).restype = ctypes.c_double
        getattr(lib, name).argtypes = [ctypes.c_double]
    for name in ("crane_det_pow", "crane_det_atan2"):
        getattr(lib, name).restype = ctypes.c_double
        getattr(lib, name).argtypes = [ctypes.c_double, ctypes.c_double]
    return lib


def ulps(got: float, exact) -> float:
    """|got - exact| in units of the last place of the double nearest exact."""
    nearest = float(exact)
    if nearest == 0:
        return abs(got) / math.ulp(0.0) if got else 0.0
    return float(abs(mpmath.mpf(got) - exact) / math.ulp(nearest))


def angles():
    near_pi_2 = [k * math.pi / 2 for k in range(-40, 41)]
    near_pi_2 += [math.nextafter(x, math.inf) for x in near_pi_2]
    shapes = [j * math.pi * e for j in range(1, 10) for e in rng.uniform(0, 1, 60)]
    return np.concatenate([rng.uniform(-1.6, 1.6, 3000), rng.uniform(-40, 40, 3000),
                           rng.uniform(-1e-6, 1e-6, 200), near_pi_2, shapes, [0.0, -0.0, 1e-300]])


@pytest.mark.parametrize("name, exact", [("crane_det_sin", mpmath.sin), ("crane_det_cos", mpmath.cos)])
def test_sin_and_cos_within_one_ulp(lib, name, exact):
    f = getattr(lib, name)
    worst = max((ulps(f(float(x)), exact(mpmath.mpf(float(x)))), x) for x in angles())
    assert worst[0] < 1.0, worst


def test_sincos_is_sin_and_cos(lib):
    lib.crane_det_sincos.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                                     ctypes.POINTER(ctypes.c_double)]
    s, c = ctypes.c_double(), ctypes.c_double()
    for x in rng.uniform(-20, 20, 200):
        lib.crane_det_sincos(float(x), ctypes.byref(s), ctypes.byref(c))
        assert (s.value, c.value) == (lib.crane_det_sin(float(x)), lib.crane_det_cos(float(x)))


def test_exp_log_pow_within_a_few_ulp(lib):
    for x in np.concatenate([rng.uniform(-700, 700, 500), rng.uniform(-1, 1, 500)]):
        assert ulps(lib.crane_det_exp(float(x)), mpmath.exp(mpmath.mpf(float(x)))) < 4, x
    for x in np.concatenate([10.0 ** rng.uniform(-300, 300, 500), rng.uniform(0.5, 2, 500)]):
        exact = mpmath.log(mpmath.mpf(float(x)))
        if abs(float(exact)) > 1e-3:   # near x = 1 the absolute error is what counts
            assert ulps(lib.crane_det_log(float(x)), exact) < 3, x
        else:
            assert abs(lib.crane_det_log(float(x)) - float(exact)) < 1e-19
    for x, y in zip(10.0 ** rng.uniform(-10, 10, 500), rng.uniform(-1, 1, 500)):
        exact = mpmath.power(mpmath.mpf(float(x)), mpmath.mpf(float(y)))
        assert ulps(lib.crane_det_pow(float(x), float(y)), exact) < 40, (x, y)
    assert lib.crane_det_exp(-800.0) == 0 and lib.crane_det_exp(800.0) == math.inf


def test_atan2_and_asin_within_a_few_ulp(lib):
    points = list(zip(rng.normal(size=1000), rng.normal(size=1000)))
    points += [(1e-3, 2.5), (-1e-3, 2.5), (1.0, 1.0), (1.0, -1.0), (0.0, -1.0), (-1.0, 0.0)]
    for y, x in points:
        exact = mpmath.atan2(mpmath.mpf(float(y)), mpmath.mpf(float(x)))
        assert ulps(lib.crane_det_atan2(float(y), float(x)), exact) < 6, (y, x)
    for x in np.concatenate([rng.uniform(-1, 1, 1000), [-1.0, 1.0, 0.0, 1e-8]]):
        assert ulps(lib.crane_det_asin(float(x)), mpmath.asin(mpmath.mpf(float(x)))) < 6, x
    assert math.isnan(lib.crane_det_asin(1.5))
