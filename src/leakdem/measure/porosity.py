"""Porosity of a disk packing by rasterising the solid onto a fine grid."""
from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _raster(x, z, r, x0, z0, h, nx, nz, solid):
    for k in range(x.shape[0]):
        i0 = max(0, int((x[k] - r[k] - x0) / h))
        i1 = min(nx - 1, int((x[k] + r[k] - x0) / h))
        j0 = max(0, int((z[k] - r[k] - z0) / h))
        j1 = min(nz - 1, int((z[k] + r[k] - z0) / h))
        rr = r[k] * r[k]
        for j in range(j0, j1 + 1):
            pz = z0 + (j + 0.5) * h - z[k]
            for i in range(i0, i1 + 1):
                px = x0 + (i + 0.5) * h - x[k]
                if px * px + pz * pz <= rr:
                    solid[j, i] = True


def solid_raster(x, z, r, bounds, resolution):
    """Boolean ``(nz, nx)`` image of the solid over ``bounds = (xmin, xmax, zmin, zmax)``
    with pixels of size ``resolution`` (m); pixel centres inside any disk are solid."""
    xmin, xmax, zmin, zmax = bounds
    nx = max(1, int(math.ceil((xmax - xmin) / resolution)))
    nz = max(1, int(math.ceil((zmax - zmin) / resolution)))
    solid = np.zeros((nz, nx), np.bool_)
    _raster(np.asarray(x, float), np.asarray(z, float), np.asarray(r, float), xmin, zmin,
            resolution, nx, nz, solid)
    return solid


def porosity(x, z, r, bounds, resolution=None, mask=None):
    """2D porosity (void area / total area) of disks over a rectangle.

    ``resolution`` defaults to a tenth of the smallest radius (area error well under 1 %);
    ``mask(X, Z) -> bool`` optionally restricts the sample to part of the rectangle (e.g.
    away from the pipe).
    """
    r = np.asarray(r, float)
    if resolution is None:
        resolution = 0.1 * float(r.min())
    solid = solid_raster(x, z, r, bounds, resolution)
    if mask is None:
        return float(1.0 - solid.mean())
    nz, nx = solid.shape
    X = bounds[0] + (np.arange(nx) + 0.5) * resolution
    Z = bounds[2] + (np.arange(nz) + 0.5) * resolution
    keep = mask(X[None, :], Z[:, None])
    keep = np.broadcast_to(keep, solid.shape)
    return float(1.0 - solid[keep].mean())


def porosity_profile(x, z, r, x_range, z_edges, resolution=None):
    """Porosity in horizontal slabs ``z_edges`` over ``x_range`` (one value per slab)."""
    return np.array([porosity(x, z, r, (x_range[0], x_range[1], z_edges[k], z_edges[k + 1]), resolution)
                     for k in range(len(z_edges) - 1)])
