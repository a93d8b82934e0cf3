"""The block solve of the mass matrix (docs/model.md, "Mass matrix") where its girder part
degenerates: both trolleys at one place, or at the supports, make the 2 x 2 Gram matrix of
the mode shapes at the trolleys singular. The accelerations must still satisfy the equations
of motion with the full mass matrix (crane_equations, checked against the independent
derivation in test_independent_derivation.py), for the block solve (N >= 3) and the direct
one (N <= 2) alike."""
import numpy as np
import pytest

from crane import Parameters
from crane.model import Equations

PLACES = {"apart": (0.0, 2.0, 8.5), "together": (0.0, 5.25, 5.25),
          "at the supports": (0.0, 1e-9, 10.5 - 1e-9), "one at a node": (0.0, 10.5 / 3, 7.0)}


@pytest.mark.parametrize("N, M", [(1, 1), (2, 2), (3, 1), (4, 2), (7, 3)])
@pytest.mark.parametrize("place", PLACES)
def test_accelerations_satisfy_the_full_equations(N, M, place):
    eq = Equations(Parameters(n_girder=N, n_rope=M))
    rng = np.random.default_rng(10 * N + M)
    pos, vel, acc = PLACES[place], (0.1, 0.2, -0.1), (0.01, 0.02, 0.03)
    for _ in range(4):
        q, qd = 0.01 * rng.normal(size=eq.n), 0.1 * rng.normal(size=eq.n)
        Mm, f, Phiq, _ = eq.static(q, pos, vel, acc, qd)
        qdd, lam = eq.accelerations(q, qd, pos, vel, acc)
        residual = Mm @ qdd + Phiq * lam - f
        assert np.abs(residual).max() < 1e-13 * np.abs(f).max()
