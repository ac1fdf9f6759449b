"""Simple initial arrangements of disks (before any settling)."""
from __future__ import annotations

import numpy as np

from ..errors import ConfigError


def lattice_fill(xmin, xmax, zmin, zmax, rmin, rmax, rng, spacing_factor=1.02, exclude=None):
    """Disks of radii uniform in [rmin, rmax] on a square lattice of pitch 2 rmax spacing_factor.

    ``exclude`` is an optional function ``(x, z, r) -> bool mask`` of positions to drop
    (e.g. inside a pipe). No two disks overlap. Returns ``x, z, r`` (m).
    """
    if not 0.0 < rmin <= rmax:
        raise ConfigError("radius", (rmin, rmax), "0 < rmin <= rmax")
    pitch = 2.0 * rmax * spacing_factor
    nx = int((xmax - xmin) // pitch)
    nz = int((zmax - zmin) // pitch)
    if nx < 1 or nz < 1:
        raise ConfigError("region", (xmin, xmax, zmin, zmax), f"a region at least {pitch:.4g} m wide and tall")
    gx, gz = np.meshgrid(xmin + pitch * (np.arange(nx) + 0.5), zmin + pitch * (np.arange(nz) + 0.5))
    x = gx.ravel()
    z = gz.ravel()
    r = rng.uniform(rmin, rmax, x.shape[0])
    if exclude is not None:
        keep = ~exclude(x, z, r)
        x, z, r = x[keep], z[keep], r[keep]
    return x, z, r
