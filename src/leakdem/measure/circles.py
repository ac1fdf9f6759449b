"""Measurement circles read from a fine map of cell stresses.

A case records the Love-Weber vertical stress of every sample on fine square cells
(``stress_fine``: the contacts whose contact point lies in each cell, divided by the cell
area; :func:`leakdem.measure.stress.stress_grid` with ``method="point"``). A measurement
circle of radius ``R`` centred at a cell centre is read from that map after the run:

    sigma_circle = sum_k A_k sigma_k / sum_k A_k

over the cells ``k`` whose centres lie within ``R`` of the circle's centre (``A_k`` the
cell areas). Since each cell's stress is its contacts' sum over its area, this is the
Love-Weber stress of the contacts in the covered cells over the covered area: PFC's
measurement circle with its boundary rounded to whole cells. On a regular grid every
``A_k`` is the same and the circle is the mean of its cells.

A circle is *valid* when all its cells lie on the grid and none touches a masked cell
(a rigid wall, the pipe: :func:`leakdem.measure.stress.wall_cell_mask`): next to a wall a
cell under-reads, since part of its area holds no grains.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = ["stencil", "circle_average", "circle_valid", "WindowPeak", "window_peaks"]


def _spacing(name, c):
    c = ck.as_1d(name, c)
    if c.size < 2:
        return c, 1.0
    d = np.diff(c)
    if not np.all(d > 0) or np.ptp(d) > 1e-6 * float(np.mean(d)):
        raise ValueError(f"{name} must be evenly spaced, increasing cell centres; got spacings "
                         f"{float(d.min()):.6g}..{float(d.max()):.6g} m")
    return c, float(np.mean(d))


def stencil(dx: float, dz: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Offsets ``(di, dj)`` (rows, columns) of the cells whose centres lie within
    ``radius`` (m) of a cell centre, on cells ``dx`` x ``dz`` (m); the centre's own cell
    always. E.g. 13 cells for ``radius = 2 dx`` on square cells."""
    r = ck.positive("radius", radius)
    dx, dz = ck.positive("dx", dx), ck.positive("dz", dz)
    ni, nj = int(np.floor(r / dz + 1e-9)), int(np.floor(r / dx + 1e-9))
    di, dj = np.meshgrid(np.arange(-ni, ni + 1), np.arange(-nj, nj + 1), indexing="ij")
    inside = (di * dz) ** 2 + (dj * dx) ** 2 <= r * r * (1 + 1e-9)
    return di[inside].astype(int), dj[inside].astype(int)


def _shift(a, di, dj):
    """``a[..., i + di, j + dj]`` at ``[..., i, j]``; NaN where that leaves the grid."""
    out = np.full(a.shape, np.nan, dtype=float)
    nz, nx = a.shape[-2:]
    src_i = slice(max(di, 0), nz + min(di, 0))
    dst_i = slice(max(-di, 0), nz + min(-di, 0))
    src_j = slice(max(dj, 0), nx + min(dj, 0))
    dst_j = slice(max(-dj, 0), nx + min(-dj, 0))
    out[..., dst_i, dst_j] = a[..., src_i, src_j]
    return out


def circle_average(x, z, field, radius):
    """Measurement circles of ``radius`` (m) centred at every cell centre.

    Parameters
    ----------
    x, z : array_like
        Cell centres (m), evenly spaced, lengths ``nx`` and ``nz``.
    field : array_like, shape (..., nz, nx)
        Cell stresses (Pa); leading axes (e.g. samples) are carried through.
    radius : float
        Circle radius (m).

    Returns
    -------
    ndarray, shape of ``field``
        The area-weighted mean of the cells whose centres lie within ``radius`` of each
        cell centre (Pa); NaN where some of those cells lie off the grid (a circle cut by
        the map's edge is not a circle) or hold NaN.
    """
    x, dx = _spacing("x", x)
    z, dz = _spacing("z", z)
    f = np.asarray(field, dtype=float)
    if f.shape[-2:] != (z.size, x.size):
        raise ValueError(f"field must end in shape (len(z), len(x)) = {(z.size, x.size)}; got {f.shape}")
    di, dj = stencil(dx, dz, radius)
    # Equal cells: equal areas, so the area weights cancel to a mean.
    acc = np.zeros(f.shape)
    for a, b in zip(di, dj):
        acc += _shift(f, int(a), int(b))
    return acc / di.size


def circle_valid(x, z, radius, exclude=None) -> np.ndarray:
    """Where a circle of ``radius`` (m) centred at a cell centre is valid: its cells all
    on the grid and none of them in ``exclude`` (bool, shape (nz, nx), e.g. cells touching
    a wall or the pipe). Returns bool, shape (nz, nx)."""
    x, dx = _spacing("x", x)
    z, dz = _spacing("z", z)
    bad = np.zeros((z.size, x.size)) if exclude is None else np.asarray(exclude, dtype=float)
    if bad.shape != (z.size, x.size):
        raise ValueError(f"exclude must have shape {(z.size, x.size)}; got {bad.shape}")
    di, dj = stencil(dx, dz, radius)
    hit = np.zeros(bad.shape)
    for a, b in zip(di, dj):
        hit += _shift(bad, int(a), int(b))
    return np.isfinite(hit) & (hit == 0)


class WindowPeak(NamedTuple):
    """The largest value in a window, per sample.

    Attributes
    ----------
    value : ndarray, shape (n,)
        The peak (field units; NaN where the window holds no finite value).
    x, z : ndarray, shape (n,)
        Centre of the circle (cell) holding it (m).
    """

    value: np.ndarray
    x: np.ndarray
    z: np.ndarray


def window_peaks(x, z, maps, window) -> WindowPeak:
    """Per sample of ``maps`` (shape (n, nz, nx) or (nz, nx)), the maximum over the cells
    where ``window`` (bool, (nz, nx)) is True and the map is finite, and where it lies."""
    x, z = ck.as_1d("x", x), ck.as_1d("z", z)
    m = np.asarray(maps, dtype=float)
    single = m.ndim == 2
    if single:
        m = m[None]
    w = np.asarray(window, bool)
    if w.shape != m.shape[-2:]:
        raise ValueError(f"window must have shape {m.shape[-2:]}; got {w.shape}")
    f = np.where(w[None] & np.isfinite(m), m, -np.inf).reshape(m.shape[0], -1)
    k = np.argmax(f, axis=1)
    best = f[np.arange(f.shape[0]), k]
    iz, ix = np.unravel_index(k, w.shape)
    ok = np.isfinite(best)
    val = np.where(ok, best, np.nan)
    px, pz = np.where(ok, x[ix], np.nan), np.where(ok, z[iz], np.nan)
    if single:
        return WindowPeak(val[:1], px[:1], pz[:1])
    return WindowPeak(val, px, pz)
