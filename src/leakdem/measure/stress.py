"""Stress from contact forces: Love-Weber averages on a grid or in circles.

Convention
----------
Compression is positive (soil-mechanics sign; PFC reports the opposite sign).
For one particle-particle contact between particles ``i`` and ``j`` with

* ``f = (fx, fz)`` the force acting ON ``j`` FROM ``i`` (N/m, per metre run),
* ``l = (lx, lz) = centre_j - centre_i`` the branch vector (m),

a compressive (repulsive) contact has ``f . l > 0``, so the Love-Weber average

    sigma_ab = (1/A) * sum_c f_a l_b                                   (Pa)

is positive in compression without a minus sign. ``A`` is the cell (or circle)
area in m^2. Forces are per metre run, so ``f l`` is in N and ``sigma`` in Pa;
this equals the 3-D average over a volume ``A * t`` of a disk slab of unit
thickness t = 1 m.
The shear component is symmetrised: ``sxz = (1/A) sum (fx lz + fz lx) / 2``.

A wall contact contributes ``f_p (x) (x_p - x_c)`` with ``f_p`` the force on the
particle, ``x_p`` its centre and ``x_c`` the contact point; this is the same
formula with the wall standing in for particle ``i`` at the contact point.

Cell assignment (``method``)
----------------------------
``"point"``
    each contact goes wholly to the cell containing its contact point;
``"branch"``
    the branch segment (from ``centre_i`` to ``centre_j``; for wall contacts
    from the contact point to the particle centre) is cut at the cell
    boundaries and each cell receives ``f (x) l`` times the fraction of the
    branch length lying in it. This is smoother for cells only a few particles
    wide and conserves the total ``sum f (x) l`` over the grid exactly.

Parts of a contact lying outside the grid are dropped. Cells partly outside the
granular body (at walls, the pipe or the free surface) under-read, since the
area includes empty space; use :func:`wall_cell_mask` to exclude cells touching
walls when looking for peaks.

One file of about 600 lines: every stress measure here reads the same per-contact
contribution (the Love-Weber sum), and splitting the cell, circle and wall variants apart
would separate them from the one sum they must agree with.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from . import _checks as ck

__all__ = [
    "Grid",
    "StressField",
    "Peak",
    "Shoulders",
    "make_grid",
    "stress_grid",
    "stress_circles",
    "particle_stress",
    "wall_cell_mask",
    "peak_stress",
    "shoulder_peaks",
]


class Grid(NamedTuple):
    """A regular grid of rectangular cells.

    Attributes
    ----------
    x_edges, z_edges : ndarray
        Cell edges (m), lengths ``nx + 1`` and ``nz + 1``.
    x, z : ndarray
        Cell centres (m), lengths ``nx`` and ``nz``.
    dx, dz : float
        Cell width and height (m).
    """

    x_edges: np.ndarray
    z_edges: np.ndarray
    x: np.ndarray
    z: np.ndarray
    dx: float
    dz: float


class StressField(NamedTuple):
    """Love-Weber stress averaged per cell. Fields have shape ``(nz, nx)``.

    Attributes
    ----------
    x, z : ndarray
        Cell centres (m).
    sxx, szz, sxz : ndarray
        Stress components (Pa), compression positive.
    count : ndarray
        Number of contacts whose contact point lies in the cell (int).
    grid : Grid
        The grid used (edges, centres, cell size).
    """

    x: np.ndarray
    z: np.ndarray
    sxx: np.ndarray
    szz: np.ndarray
    sxz: np.ndarray
    count: np.ndarray
    grid: Grid


class Peak(NamedTuple):
    """Location and value of a field maximum.

    Attributes
    ----------
    value : float
        Maximum value (field units, Pa for stresses); NaN when no cell qualified.
    x, z : float
        Centre of the cell holding the maximum (m); NaN when none.
    ix, iz : int
        Column and row index of that cell; -1 when none.
    """

    value: float
    x: float
    z: float
    ix: int
    iz: int


class Shoulders(NamedTuple):
    """The two shoulder peaks left and right of the defect axis.

    Attributes
    ----------
    left, right : Peak
        Maxima with ``x < x_axis`` and ``x > x_axis`` respectively.
    max : Peak
        The larger of the two.
    """

    left: Peak
    right: Peak
    max: Peak


def make_grid(bounds, cell):
    """Build a regular grid of near-square cells covering a rectangle.

    Parameters
    ----------
    bounds : sequence of 4 float
        ``(xmin, xmax, zmin, zmax)`` in m.
    cell : float or (float, float)
        Target cell size (m); a pair gives ``(dx, dz)``. The number of cells
        along each side is ``round(length / cell)`` (at least 1) and the cell
        size is then adjusted to ``length / n`` so the grid fits ``bounds``
        exactly; e.g. an 8 m x 4 m box with ``cell=0.1`` gives 80 x 40 cells.

    Returns
    -------
    Grid
    """
    b = ck.rect("bounds", bounds)
    if np.ndim(cell) == 0:
        cx = cz = ck.positive("cell", cell)
    else:
        if len(cell) != 2:
            raise ValueError(f"cell must be a number or a pair (dx, dz) in m; got {cell!r}")
        cx, cz = ck.positive("cell[0]", cell[0]), ck.positive("cell[1]", cell[1])
    nx = max(1, int(round((b[1] - b[0]) / cx)))
    nz = max(1, int(round((b[3] - b[2]) / cz)))
    xe = np.linspace(b[0], b[1], nx + 1)
    ze = np.linspace(b[2], b[3], nz + 1)
    return Grid(xe, ze, 0.5 * (xe[1:] + xe[:-1]), 0.5 * (ze[1:] + ze[:-1]),
                (b[1] - b[0]) / nx, (b[3] - b[2]) / nz)


@numba.njit(cache=True)
def _branch_split(xs, zs, lx, lz, vxx, vzz, vxz, x0, z0, dx, dz, nx, nz, out):
    """Accumulate f(x)l into cells in proportion to branch length per cell."""
    n = xs.shape[0]
    lmax = 0.0
    for k in range(n):
        lk = max(abs(lx[k]), abs(lz[k]))
        if lk > lmax:
            lmax = lk
    # a branch crosses at most ceil(|l|/d)+1 lines per direction
    nbuf = 4 + 2 * (int(lmax / min(dx, dz)) + 2)
    buf = np.empty(nbuf)
    for k in range(n):
        px, pz, ax, az = xs[k], zs[k], lx[k], lz[k]
        m = 0
        buf[m] = 0.0
        m += 1
        buf[m] = 1.0
        m += 1
        if ax != 0.0:
            a = min(px, px + ax)
            b = max(px, px + ax)
            i0 = int(np.ceil((a - x0) / dx))
            i1 = int(np.floor((b - x0) / dx))
            for i in range(i0, i1 + 1):
                t = (x0 + i * dx - px) / ax
                if 0.0 < t < 1.0:
                    buf[m] = t
                    m += 1
        if az != 0.0:
            a = min(pz, pz + az)
            b = max(pz, pz + az)
            i0 = int(np.ceil((a - z0) / dz))
            i1 = int(np.floor((b - z0) / dz))
            for i in range(i0, i1 + 1):
                t = (z0 + i * dz - pz) / az
                if 0.0 < t < 1.0:
                    buf[m] = t
                    m += 1
        # insertion sort: only a handful of crossings per branch
        for a_ in range(1, m):
            key = buf[a_]
            b_ = a_ - 1
            while b_ >= 0 and buf[b_] > key:
                buf[b_ + 1] = buf[b_]
                b_ -= 1
            buf[b_ + 1] = key
        for q in range(m - 1):
            w = buf[q + 1] - buf[q]
            if w <= 0.0:
                continue
            tm = 0.5 * (buf[q] + buf[q + 1])
            ix = int(np.floor((px + tm * ax - x0) / dx))
            iz = int(np.floor((pz + tm * az - z0) / dz))
            if 0 <= ix < nx and 0 <= iz < nz:
                out[0, iz, ix] += w * vxx[k]
                out[1, iz, ix] += w * vzz[k]
                out[2, iz, ix] += w * vxz[k]


def _cell_index(px, pz, grid):
    """Flat cell index of points, -1 outside the grid."""
    nx, nz = grid.x.size, grid.z.size
    ix = np.floor((px - grid.x_edges[0]) / grid.dx).astype(np.int64)
    iz = np.floor((pz - grid.z_edges[0]) / grid.dz).astype(np.int64)
    ok = (ix >= 0) & (ix < nx) & (iz >= 0) & (iz < nz)
    return np.where(ok, iz * nx + ix, -1)


def _terms(cx, cz, fx, fz, lx, lz, xi, zi, wall):
    """Validate and concatenate particle-particle and wall contact terms."""
    cx = ck.as_1d("cx", cx)
    n = cx.size
    cz, fx, fz, lx, lz = (ck.as_1d(nm, a, size=n) for nm, a in
                          (("cz", cz), ("fx", fx), ("fz", fz), ("lx", lx), ("lz", lz)))
    xi = None if xi is None else ck.as_1d("xi", xi, size=n)
    zi = None if zi is None else ck.as_1d("zi", zi, size=n)
    if wall is not None:
        if len(wall) != 6:
            raise ValueError(
                "wall must be a tuple (cx, cz, fx, fz, xp, zp) of wall-contact point, "
                f"force on the particle and particle centre; got {len(wall)} items"
            )
        wcx = ck.as_1d("wall[0] (cx)", wall[0])
        nw = wcx.size
        wcz, wfx, wfz, wxp, wzp = (ck.as_1d(f"wall[{q + 1}]", a, size=nw)
                                   for q, a in enumerate(wall[1:]))
        cx, cz = np.concatenate([cx, wcx]), np.concatenate([cz, wcz])
        fx, fz = np.concatenate([fx, wfx]), np.concatenate([fz, wfz])
        lx, lz = np.concatenate([lx, wxp - wcx]), np.concatenate([lz, wzp - wcz])
        if xi is not None:
            # the wall end of the branch is the contact point itself
            xi, zi = np.concatenate([xi, wcx]), np.concatenate([zi, wcz])
    return cx, cz, fx, fz, lx, lz, xi, zi


def stress_grid(cx, cz, fx, fz, lx, lz, bounds, cell, *, method="point",
                xi=None, zi=None, wall=None):
    """Love-Weber stress tensor averaged over square cells.

    Parameters
    ----------
    cx, cz : array_like, shape (nc,)
        Contact points (m).
    fx, fz : array_like, shape (nc,)
        Contact force acting on particle ``j`` from particle ``i`` (N/m).
    lx, lz : array_like, shape (nc,)
        Branch vector ``centre_j - centre_i`` (m).
    bounds : sequence of 4 float
        Grid rectangle ``(xmin, xmax, zmin, zmax)`` (m).
    cell : float or (float, float)
        Cell size (m); see :func:`make_grid`.
    method : {"point", "branch"}
        Cell assignment: whole contact to the cell of its contact point, or
        branch split by length over the cells it crosses (module docstring).
    xi, zi : array_like, shape (nc,), optional
        Centre of particle ``i`` (m); required for ``method="branch"``.
    wall : tuple of 6 array_like, optional
        Wall contacts ``(cx, cz, fx, fz, xp, zp)``: contact point (m), force
        on the particle (N/m) and the particle centre (m). Omitted by default,
        in which case only particle-particle contacts are averaged.

    Returns
    -------
    StressField
        Cell centres, ``sxx``, ``szz``, ``sxz`` (Pa, compression positive,
        shape ``(nz, nx)``) and per-cell contact counts.

    Notes
    -----
    Cells are ``grid.dx * grid.dz`` in area; a unit thickness is implied.
    """
    ck.choice("method", method, ("point", "branch"))
    if method == "branch" and (xi is None or zi is None):
        raise ValueError("method='branch' needs xi and zi (centre of particle i); got None")
    grid = make_grid(bounds, cell)
    cx, cz, fx, fz, lx, lz, xi, zi = _terms(cx, cz, fx, fz, lx, lz, xi, zi, wall)
    nx, nz = grid.x.size, grid.z.size
    vxx, vzz, vxz = fx * lx, fz * lz, 0.5 * (fx * lz + fz * lx)
    idx = _cell_index(cx, cz, grid)
    ok = idx >= 0
    count = np.bincount(idx[ok], minlength=nx * nz).reshape(nz, nx)
    if method == "point":
        sums = np.stack([np.bincount(idx[ok], weights=v[ok], minlength=nx * nz)
                         for v in (vxx, vzz, vxz)]).reshape(3, nz, nx)
    else:
        sums = np.zeros((3, nz, nx))
        if cx.size:
            _branch_split(xi, zi, lx, lz, vxx, vzz, vxz, grid.x_edges[0], grid.z_edges[0],
                          grid.dx, grid.dz, nx, nz, sums)
    area = grid.dx * grid.dz
    return StressField(grid.x, grid.z, sums[0] / area, sums[1] / area, sums[2] / area,
                       count, grid)


def stress_circles(cx, cz, fx, fz, lx, lz, centres, radius, *, wall=None):
    """Love-Weber stress in measurement circles (PFC-style "measure" regions).

    Each contact whose contact point lies inside a circle contributes
    ``f (x) l`` to it, divided by the circle area ``pi * radius**2``. This is
    the contact-based variant; PFC's own measure logic sums over particles
    with centres in the circle and corrects by porosity, which agrees up to
    boundary effects of order one particle diameter / radius.

    Parameters
    ----------
    cx, cz, fx, fz, lx, lz : array_like, shape (nc,)
        Contacts as in :func:`stress_grid`.
    centres : array_like, shape (k, 2)
        Circle centres ``(x, z)`` (m).
    radius : float
        Circle radius (m).
    wall : tuple, optional
        Wall contacts as in :func:`stress_grid`.

    Returns
    -------
    sxx, szz, sxz : ndarray, shape (k,)
        Stress (Pa, compression positive).
    count : ndarray, shape (k,)
        Contacts in each circle.
    """
    rad = ck.positive("radius", radius)
    c = np.asarray(centres, dtype=float)
    if c.ndim == 1 and c.size == 2:
        c = c[None, :]
    if c.ndim != 2 or c.shape[1] != 2:
        raise ValueError(f"centres must have shape (k, 2); got {np.shape(centres)}")
    cx, cz, fx, fz, lx, lz, _, _ = _terms(cx, cz, fx, fz, lx, lz, None, None, wall)
    vxx, vzz, vxz = fx * lx, fz * lz, 0.5 * (fx * lz + fz * lx)
    area = np.pi * rad * rad
    out = np.zeros((4, c.shape[0]))
    for k, (x0, z0) in enumerate(c):
        inside = (cx - x0) ** 2 + (cz - z0) ** 2 <= rad * rad
        out[0, k] = vxx[inside].sum() / area
        out[1, k] = vzz[inside].sum() / area
        out[2, k] = vxz[inside].sum() / area
        out[3, k] = inside.sum()
    return out[0], out[1], out[2], out[3].astype(np.int64)


def particle_stress(x, z, r, i, j, cx, cz, fx, fz, *, wall=None):
    """Love-Weber stress of each particle from the contacts it takes part in.

    ``sigma_p = -(1/A_p) * sum_c f_c (x) (x_c - x_p)`` summed over the contacts
    ``c`` of particle ``p``, with ``f_c`` the force ON ``p`` (N/m), ``x_c`` the
    contact point and ``x_p`` the particle centre (m). The minus sign makes
    compression positive, as in :func:`stress_grid`. The shear component is
    symmetrised, ``sxz = (s_xz + s_zx) / 2``.

    ``A_p = pi r_p^2`` is the disk's own area, so this is the stress inside the
    grain. It is larger than a continuum (cell) stress of the packing by about
    ``1 / (1 - n)``: ``sum_p A_p sigma_p`` equals the cell sum ``sum_c f (x) l``
    over the same contacts, so a cell average is ``sum_p A_p sigma_p / A_cell``.
    The disk area is used rather than a porosity-inflated one because it needs
    no local porosity estimate and keeps that identity exact.

    Parameters
    ----------
    x, z, r : array_like, shape (np,)
        Particle centres and radii (m).
    i, j : array_like of int, shape (nc,)
        Indices of the two particles of each particle-particle contact.
    cx, cz : array_like, shape (nc,)
        Contact points (m).
    fx, fz : array_like, shape (nc,)
        Force on ``j`` from ``i`` (N/m); ``i`` receives the opposite force.
    wall : tuple of 5 array_like, optional
        Wall contacts ``(p, cx, cz, fx, fz)``: particle index, contact point (m)
        and force on the particle (N/m).

    Returns
    -------
    sxx, szz, sxz : ndarray, shape (np,)
        Stress (Pa, compression positive); 0 for a particle without contacts.

    Examples
    --------
    A disk of radius r squeezed between two opposite forces F along x carries
    ``sxx = 2 F r / (pi r^2)``.
    """
    x = ck.as_1d("x", x)
    n = x.size
    z, r = ck.as_1d("z", z, size=n), ck.as_1d("r", r, size=n)
    i = ck.as_1d("i", i, dtype=np.int64)
    nc = i.size
    j = ck.as_1d("j", j, dtype=np.int64, size=nc)
    cx, cz, fx, fz = (ck.as_1d(nm, a, size=nc) for nm, a in
                      (("cx", cx), ("cz", cz), ("fx", fx), ("fz", fz)))
    # Each contact acts on j with +f and on i with -f.
    who = [j, i]
    gx, gz = [fx, -fx], [fz, -fz]
    px, pz = [cx, cx], [cz, cz]
    if wall is not None:
        if len(wall) != 5:
            raise ValueError("wall must be a tuple (p, cx, cz, fx, fz) of particle index, "
                             f"contact point and force on the particle; got {len(wall)} items")
        wp = ck.as_1d("wall[0] (p)", wall[0], dtype=np.int64)
        wcx, wcz, wfx, wfz = (ck.as_1d(f"wall[{q + 1}]", a, size=wp.size)
                              for q, a in enumerate(wall[1:]))
        who.append(wp)
        gx.append(wfx)
        gz.append(wfz)
        px.append(wcx)
        pz.append(wcz)
    who = np.concatenate(who)
    if who.size and (who.min() < 0 or who.max() >= n):
        raise ValueError(f"contact particle indices must lie in [0, {n}); got {who.min()}..{who.max()}")
    gx, gz = np.concatenate(gx), np.concatenate(gz)
    bx, bz = np.concatenate(px) - x[who], np.concatenate(pz) - z[who]
    area = np.pi * r * r
    sxx = -np.bincount(who, weights=gx * bx, minlength=n) / area
    szz = -np.bincount(who, weights=gz * bz, minlength=n) / area
    sxz = -0.5 * np.bincount(who, weights=gx * bz + gz * bx, minlength=n) / area
    return sxx, szz, sxz


def wall_cell_mask(grid, *, box=None, circles=(), margin=0.0):
    """Cells touching rigid walls (to be excluded from peak searches).

    Parameters
    ----------
    grid : Grid or StressField
        The grid (a StressField's ``grid`` is used).
    box : sequence of 3 or 4 float, optional
        Box walls ``(xmin, xmax, zmin[, zmax])`` (m): a cell touches the left
        wall if its left edge is within ``margin`` of ``xmin``, and so on. The
        top is usually a free surface; give ``zmax`` only for a lid.
    circles : sequence of (xc, zc, R)
        Circular walls such as the pipe (m); a cell touches one when the
        distance from the circle centre to the cell rectangle is <= R + margin
        (cells inside the pipe are therefore masked as well).
    margin : float
        Extra clearance (m), >= 0.

    Returns
    -------
    ndarray of bool, shape (nz, nx)
        True where the cell touches a wall.
    """
    if isinstance(grid, StressField):
        grid = grid.grid
    mg = ck.nonneg("margin", margin)
    xe, ze = grid.x_edges, grid.z_edges
    XL, ZL = np.meshgrid(xe[:-1], ze[:-1])
    XH, ZH = np.meshgrid(xe[1:], ze[1:])
    mask = np.zeros(XL.shape, dtype=bool)
    tol = 1e-12 * max(1.0, abs(xe[-1]), abs(ze[-1]))
    if box is not None:
        b = [float(v) for v in box]
        if len(b) not in (3, 4):
            raise ValueError(f"box must be (xmin, xmax, zmin[, zmax]) in m; got {box!r}")
        mask |= XL <= b[0] + mg + tol
        mask |= XH >= b[1] - mg - tol
        mask |= ZL <= b[2] + mg + tol
        if len(b) == 4:
            mask |= ZH >= b[3] - mg - tol
    for circ in circles:
        if len(circ) != 3:
            raise ValueError(f"each circle must be (xc, zc, R) in m; got {circ!r}")
        xc0, zc0, rr = (float(v) for v in circ)
        ddx = np.maximum(np.maximum(XL - xc0, 0.0), xc0 - XH)
        ddz = np.maximum(np.maximum(ZL - zc0, 0.0), zc0 - ZH)
        mask |= np.hypot(ddx, ddz) <= rr + mg + tol
    return mask


def _argmax_peak(x, z, field, sel):
    """Peak over cells where ``sel`` is True and the field is finite."""
    f = np.where(sel & np.isfinite(field), field, -np.inf)
    if not np.isfinite(f).any():
        return Peak(np.nan, np.nan, np.nan, -1, -1)
    iz, ix = np.unravel_index(int(np.argmax(f)), f.shape)
    return Peak(float(field[iz, ix]), float(x[ix]), float(z[iz]), int(ix), int(iz))


def _field_args(x, z, field, exclude):
    x = ck.as_1d("x", x)
    z = ck.as_1d("z", z)
    field = np.asarray(field, dtype=float)
    if field.shape != (z.size, x.size):
        raise ValueError(
            f"field must have shape (len(z), len(x)) = {(z.size, x.size)}; got {field.shape}"
        )
    if exclude is None:
        exclude = np.zeros(field.shape, dtype=bool)
    else:
        exclude = np.asarray(exclude)
        if exclude.shape != field.shape or exclude.dtype != np.bool_:
            raise ValueError(
                f"exclude must be a boolean array of shape {field.shape}; "
                f"got {exclude.dtype} {exclude.shape}"
            )
    return x, z, field, exclude


def peak_stress(x, z, field, *, region=None, exclude=None):
    """Domain-wide (or regional) peak of a cell field, e.g. ``szz``.

    Parameters
    ----------
    x, z : array_like
        Cell centres (m), lengths ``nx`` and ``nz``.
    field : array_like, shape (nz, nx)
        Cell values (Pa).
    region : sequence of 4 float, optional
        ``(xmin, xmax, zmin, zmax)`` (m); only cells whose centre lies inside
        (inclusive) are searched.
    exclude : ndarray of bool, shape (nz, nx), optional
        Cells to skip, e.g. from :func:`wall_cell_mask`.

    Returns
    -------
    Peak
        Value (Pa) and cell-centre position (m); NaN/-1 if no cell qualifies.
    """
    x, z, field, exclude = _field_args(x, z, field, exclude)
    X, Z = np.meshgrid(x, z)
    sel = ~exclude
    if region is not None:
        r = ck.rect("region", region)
        sel &= (X >= r[0]) & (X <= r[1]) & (Z >= r[2]) & (Z <= r[3])
    return _argmax_peak(x, z, field, sel)


def shoulder_peaks(x, z, field, *, x_axis, z_band, min_offset=0.0, max_offset=None,
                   exclude=None):
    """Maxima of a field left and right of the defect axis ("shoulders").

    Parameters
    ----------
    x, z : array_like
        Cell centres (m).
    field : array_like, shape (nz, nx)
        Cell values, normally ``szz`` (Pa).
    x_axis : float
        Horizontal position of the defect / pipe axis (m).
    z_band : (float, float)
        Elevation band ``(zmin, zmax)`` (m) searched, e.g. from the pipe crown
        to some height above it; cell centres inclusive.
    min_offset : float
        Cells with ``|x - x_axis| < min_offset`` (m) are skipped (>= 0).
    max_offset : float, optional
        Cells with ``|x - x_axis| > max_offset`` (m) are skipped.
    exclude : ndarray of bool, shape (nz, nx), optional
        Cells to skip (walls).

    Returns
    -------
    Shoulders
        ``left`` (x < x_axis), ``right`` (x > x_axis) and ``max`` peaks.
    """
    x, z, field, exclude = _field_args(x, z, field, exclude)
    xa = float(x_axis)
    if not np.isfinite(xa):
        raise ValueError(f"x_axis must be a finite position in m; got {x_axis!r}")
    try:
        zlo, zhi = (float(v) for v in z_band)
    except (TypeError, ValueError):
        raise ValueError(f"z_band must be a pair (zmin, zmax) in m; got {z_band!r}") from None
    if not zlo < zhi:
        raise ValueError(f"z_band must satisfy zmin < zmax; got {z_band!r}")
    mo = ck.nonneg("min_offset", min_offset)
    Mo = np.inf if max_offset is None else ck.positive("max_offset", max_offset)
    X, Z = np.meshgrid(x, z)
    d = X - xa
    band = (~exclude) & (Z >= zlo) & (Z <= zhi) & (np.abs(d) >= mo) & (np.abs(d) <= Mo)
    left = _argmax_peak(x, z, field, band & (d < 0))
    right = _argmax_peak(x, z, field, band & (d > 0))
    cand = [p for p in (left, right) if np.isfinite(p.value)]
    best = max(cand, key=lambda p: p.value) if cand else left
    return Shoulders(left, right, best)
