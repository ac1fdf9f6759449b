"""Fast point-in-triangle location on a fixed triangulation.

A uniform background grid stores, per bin, the triangles whose bounding box
overlaps it (CSR lists).  A point is tested only against the triangles of its
bin, with barycentric coordinates.  About 100k points locate in a few
hundredths of a second, against minutes for ``var(points)`` in FiPy.
"""
from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["TriangleLocator"]


@nb.njit(cache=True)
def _count_bins(tri_bbox_bins, nbx, nby):
    counts = np.zeros(nbx * nby + 1, dtype=np.int64)
    for t in range(tri_bbox_bins.shape[0]):
        i0, i1, j0, j1 = tri_bbox_bins[t]
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                counts[j * nbx + i + 1] += 1
    return counts


@nb.njit(cache=True)
def _fill_bins(tri_bbox_bins, nbx, offsets):
    fill = offsets[:-1].copy()
    items = np.empty(offsets[-1], dtype=np.int64)
    for t in range(tri_bbox_bins.shape[0]):
        i0, i1, j0, j1 = tri_bbox_bins[t]
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                b = j * nbx + i
                items[fill[b]] = t
                fill[b] += 1
    return items


@nb.njit(cache=True, inline="always")
def _inside(t, x, z, tx, tz, eps):
    ax = tx[t, 0]; az = tz[t, 0]
    e1x = tx[t, 1] - ax; e1z = tz[t, 1] - az
    e2x = tx[t, 2] - ax; e2z = tz[t, 2] - az
    det = e1x * e2z - e1z * e2x
    dx = x - ax; dz = z - az
    l1 = (dx * e2z - dz * e2x) / det
    l2 = (e1x * dz - e1z * dx) / det
    return l1 >= -eps and l2 >= -eps and l1 + l2 <= 1.0 + eps


@nb.njit(cache=True, parallel=True)
def _locate(px, pz, hint, x0, z0, inv_dx, nbx, nby, offsets, items, tx, tz, eps):
    n = px.shape[0]
    out = np.full(n, -1, dtype=np.int64)
    nh = hint.shape[0]
    for k in nb.prange(n):
        if nh > 0:
            h = hint[k % nh]
            if h >= 0 and _inside(h, px[k], pz[k], tx, tz, eps):
                out[k] = h
                continue
        fi = (px[k] - x0) * inv_dx
        fj = (pz[k] - z0) * inv_dx
        if not (fi >= 0.0 and fj >= 0.0 and fi < nbx and fj < nby):
            continue  # also rejects NaN
        b = int(fj) * nbx + int(fi)
        for s in range(offsets[b], offsets[b + 1]):
            t = items[s]
            if _inside(t, px[k], pz[k], tx, tz, eps):
                out[k] = t
                break
    return out


class TriangleLocator:
    """Locate points in a triangulation with a uniform background grid.

    Parameters
    ----------
    vertices : (nv, 2) ndarray
        Vertex coordinates (m).
    triangles : (nt, 3) int ndarray
        Vertex indices of each triangle.
    bin_size : float, optional
        Edge of a background bin (m); default is the median triangle edge,
        so a bin holds a handful of triangles even where the mesh is fine.
    """

    def __init__(self, vertices, triangles, bin_size=None):
        v = np.asarray(vertices, dtype=np.float64)
        t = np.asarray(triangles, dtype=np.int64)
        self.tx = np.ascontiguousarray(v[t, 0])
        self.tz = np.ascontiguousarray(v[t, 1])
        if bin_size is None:
            edges = np.hypot(self.tx - np.roll(self.tx, 1, axis=1),
                             self.tz - np.roll(self.tz, 1, axis=1))
            bin_size = float(np.median(edges))
        lo = v.min(axis=0)
        hi = v.max(axis=0)
        self.x0, self.z0 = float(lo[0]), float(lo[1])
        self.inv_dx = 1.0 / bin_size
        self.nbx = int(np.floor((hi[0] - lo[0]) * self.inv_dx)) + 1
        self.nby = int(np.floor((hi[1] - lo[1]) * self.inv_dx)) + 1
        bb = np.empty((t.shape[0], 4), dtype=np.int64)
        bb[:, 0] = np.floor((self.tx.min(1) - self.x0) * self.inv_dx)
        bb[:, 1] = np.floor((self.tx.max(1) - self.x0) * self.inv_dx)
        bb[:, 2] = np.floor((self.tz.min(1) - self.z0) * self.inv_dx)
        bb[:, 3] = np.floor((self.tz.max(1) - self.z0) * self.inv_dx)
        bb[:, 0:2] = np.clip(bb[:, 0:2], 0, self.nbx - 1)
        bb[:, 2:4] = np.clip(bb[:, 2:4], 0, self.nby - 1)
        self.offsets = np.cumsum(_count_bins(bb, self.nbx, self.nby))
        self.items = _fill_bins(bb, self.nbx, self.offsets)

    def locate(self, x, z, eps=1e-12, hint=None):
        """Index of the triangle holding each point, -1 outside the mesh.

        Parameters
        ----------
        x, z : array_like
            Point coordinates (m).
        eps : float
            Tolerance on barycentric coordinates, so points on a shared edge
            are found (in either neighbour).

        Returns
        -------
        ndarray of int64
        """
        x = np.ascontiguousarray(x, dtype=np.float64)
        z = np.ascontiguousarray(z, dtype=np.float64)
        hint = (np.empty(0, dtype=np.int64) if hint is None
                else np.ascontiguousarray(hint, dtype=np.int64))
        return _locate(x, z, hint, self.x0, self.z0, self.inv_dx, self.nbx, self.nby,
                       self.offsets, self.items, self.tx, self.tz, eps)
