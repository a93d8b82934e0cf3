"""Small vibrations about the static equilibrium: natural frequencies and mode shapes.

They are those of the linearization (``crane.linearize``): the undamped eigenproblem of its
reduced stiffness and mass, T'KT v = omega^2 T'MT v, on the constraint's tangent space.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from .linearization import linearize
from .parameters import Parameters


def natural_frequencies(params: Parameters):
    """Angular frequencies (rad/s, ascending) and mode shapes (columns, in q) at equilibrium."""
    lin = linearize(params)
    w2, V = scipy.linalg.eigh(lin.stiffness, lin.mass)
    return np.sqrt(np.clip(w2, 0, None)), lin.T @ V
