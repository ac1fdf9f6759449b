"""Particle displacements: peak vertical displacement and gridded maps.

Sign: ``uz = z - z0`` is negative for downward motion. The paper's Figure 7
and Figure 12 report downward displacement, so :func:`peak_vertical_displacement`
defaults to ``mode="down"``: the maximum of ``z0 - z`` (m, positive down) over
alive particles. ``mode="abs"`` gives the maximum of ``|z - z0|`` instead.
Removed particles are excluded (their last position is not meaningful).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck
from .stress import make_grid

__all__ = ["PeakDisplacement", "DisplacementField", "peak_vertical_displacement",
           "displacement_grid"]


class PeakDisplacement(NamedTuple):
    """Largest vertical displacement of a particle.

    Attributes
    ----------
    value : float
        Displacement (m); positive down for ``mode="down"``. NaN if no
        particle qualified.
    index : int
        Particle index; -1 if none.
    x, z : float
        Current position of that particle (m).
    """

    value: float
    index: int
    x: float
    z: float


class DisplacementField(NamedTuple):
    """Displacement averaged per grid cell; fields have shape ``(nz, nx)``.

    Attributes
    ----------
    x, z : ndarray
        Cell centres (m).
    ux, uz : ndarray
        Mean displacement components ``x - x0``, ``z - z0`` (m; ``uz < 0``
        downward); NaN in cells with no particle.
    count : ndarray of int
        Particles per cell.
    """

    x: np.ndarray
    z: np.ndarray
    ux: np.ndarray
    uz: np.ndarray
    count: np.ndarray


def peak_vertical_displacement(z, z0, *, alive=None, mode="down", mask=None, x=None):
    """Peak vertical displacement over alive particles.

    Parameters
    ----------
    z, z0 : array_like, shape (np,)
        Current and initial vertical centre positions (m).
    alive : ndarray of bool, optional
        Particles still in the system.
    mode : {"down", "abs"}
        ``max(z0 - z)`` (downward, default) or ``max(|z - z0|)``.
    mask : ndarray of bool, optional
        Further restriction (e.g. particles initially in a region).
    x : array_like, optional
        Current horizontal positions (m), only used to report the position.

    Returns
    -------
    PeakDisplacement
    """
    z = ck.as_1d("z", z)
    z0 = ck.as_1d("z0", z0, size=z.size)
    ck.choice("mode", mode, ("down", "abs"))
    sel = ck.bool_mask("alive", alive, z.size) & ck.bool_mask("mask", mask, z.size)
    u = z0 - z if mode == "down" else np.abs(z - z0)
    if not sel.any():
        return PeakDisplacement(np.nan, -1, np.nan, np.nan)
    k = int(np.argmax(np.where(sel, u, -np.inf)))
    xk = np.nan if x is None else float(ck.as_1d("x", x, size=z.size)[k])
    return PeakDisplacement(float(u[k]), k, xk, float(z[k]))


def displacement_grid(x, z, x0, z0, bounds, cell, *, alive=None, at="current"):
    """Map of mean particle displacement on square cells.

    Parameters
    ----------
    x, z, x0, z0 : array_like, shape (np,)
        Current and initial centres (m).
    bounds : sequence of 4 float
        ``(xmin, xmax, zmin, zmax)`` (m).
    cell : float
        Cell size (m); see :func:`leakdem.measure.stress.make_grid`.
    alive : ndarray of bool, optional
        Particles to include.
    at : {"current", "initial"}
        Bin particles by current position (Eulerian map, as in a contour of
        the present state) or by initial position (Lagrangian map).

    Returns
    -------
    DisplacementField
    """
    x = ck.as_1d("x", x)
    n = x.size
    z, x0, z0 = (ck.as_1d(nm, a, size=n) for nm, a in (("z", z), ("x0", x0), ("z0", z0)))
    ck.choice("at", at, ("current", "initial"))
    sel = ck.bool_mask("alive", alive, n)
    g = make_grid(bounds, cell)
    px, pz = (x, z) if at == "current" else (x0, z0)
    nx, nz = g.x.size, g.z.size
    ix = np.floor((px - g.x_edges[0]) / g.dx).astype(np.int64)
    iz = np.floor((pz - g.z_edges[0]) / g.dz).astype(np.int64)
    ok = sel & (ix >= 0) & (ix < nx) & (iz >= 0) & (iz < nz)
    flat = (iz * nx + ix)[ok]
    cnt = np.bincount(flat, minlength=nx * nz)
    sx = np.bincount(flat, weights=(x - x0)[ok], minlength=nx * nz)
    sz = np.bincount(flat, weights=(z - z0)[ok], minlength=nx * nz)
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(cnt > 0, sx / cnt, np.nan)
        uz = np.where(cnt > 0, sz / cnt, np.nan)
    return DisplacementField(g.x, g.z, ux.reshape(nz, nx), uz.reshape(nz, nx),
                             cnt.reshape(nz, nx))
