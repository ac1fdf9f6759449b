"""Raster porosity against exact areas."""
import math

import numpy as np
import pytest

from leakdem.measure import porosity


def test_porosity_of_known_packing():
    """Non-overlapping disks (jittered lattice): solid area is exactly sum(pi r^2)."""
    rng = np.random.default_rng(0)
    d = 0.01
    g = (np.arange(40) + 0.5) * d
    X, Z = np.meshgrid(g, g)
    x = X.ravel() + rng.uniform(-0.1, 0.1, X.size) * d
    z = Z.ravel() + rng.uniform(-0.1, 0.1, X.size) * d
    r = rng.uniform(0.3, 0.4, X.size) * d
    exact = 1 - np.sum(np.pi * r ** 2) / 0.4 ** 2
    n = porosity(x, z, r, (0, 0.4, 0, 0.4))  # default pixel: a tenth of the smallest radius
    assert n == pytest.approx(exact, abs=2e-3)


def test_masked_region():
    n = porosity([0.5], [0.5], [0.2], (0, 1, 0, 1), resolution=0.002,
                 mask=lambda X, Z: (X - 0.5) ** 2 + (Z - 0.5) ** 2 < 0.2 ** 2)
    assert n == pytest.approx(0.0, abs=1e-9)
