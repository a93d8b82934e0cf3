"""Cranes and closed-form answers more than one test module uses."""
from __future__ import annotations

from crane import Parameters


def with_strain(strain: float) -> Parameters:
    """The baseline crane with rope 1 as soft as gives this static strain at its trolley."""
    p = Parameters()
    tension = p.mp * p.g / 2 + p.mu_r * p.g * p.l1
    return p.replace(EA1=tension / strain)


def two_load_deflection(x, loads, L, EI):
    """Simply supported beam, point loads (position, force): deflection at x (m)."""
    w = 0.0
    for a, P in loads:
        b = L - a
        if x <= a:
            w += P * b * x * (L**2 - b**2 - x**2) / (6 * L * EI)
        else:
            w += P * a * (L - x) * (2 * L * x - a**2 - x**2) / (6 * L * EI)
    return w
