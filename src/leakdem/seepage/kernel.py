"""Solid fraction smoothed by a kernel of physical width, integrated over the fluid cells.

The solid-fraction field ``phi(x) = sum_p A_p W(x - x_p)`` (``A_p = pi r_p^2``) is built
independently of the fluid mesh: ``W`` is a tensor product of two 1D biweight kernels
``w(u) = 15/16 (1 - u^2)^2 / b`` on ``|u| = |x| / b <= 1``, half-width ``b = width / 2``
(``width = seepage.kernel_diameters * d_p``, the side of the kernel's square support;
standard deviation per axis ``b / sqrt(7) = 0.19 width``).

Two steps, both conservative:

1. **Deposit on an auxiliary grid.** A uniform grid of spacing ``s = b / 4`` (independent
   of the fluid cells; coarsened where that would exceed ``MAX_GRID_CELLS``) receives each particle's kernel integrated *exactly* over every
   grid square: the biweight's cumulative function is a polynomial, so the weight of
   square ``(i, j)`` is ``(F(x_{i+1}) - F(x_i)) (F(z_{j+1}) - F(z_j))`` and the weights of
   one particle sum to 1 to round-off (telescoping).
2. **Grid to cells.** The exact overlap area of every grid square with every triangle
   (polygon clipping, computed once per mesh) carries a square's solid to the triangles
   it overlaps in proportion to area, i.e. the field is taken uniform within a grid
   square.  This is the only approximation (the quadrature): measured against a grid 4x
   finer (``tests/seepage/test_seepage_kernel.py``) the cell solid fraction differs by at
   most 0.01 (absolute) on the case mesh, far below the scatter of the centre binning.

Boundaries: the kernel of a particle near a wall, the pipe or the water table reaches
outside the fluid domain.  That mass is not lost: each particle's grid weights are
multiplied by the fraction of each square inside the domain and renormalised to sum to
1 (a per-particle renormalisation over the domain), so every particle whose centre lies
in the fluid mesh puts exactly ``A_p`` into it; particles whose centre is outside (above
the water table, in the pipe, dead) put nothing, as with the centre binning.  Total solid
area is therefore conserved to round-off.

Cost, 146,000 particles on the 8,294-cell case mesh: see
``benchmarks/bench_seepage.py``.
"""
from __future__ import annotations

import numba as nb
import numpy as np
import scipy.sparse as sp

__all__ = ["KernelSolidFraction", "triangle_rect_overlaps", "GRID_PER_HALFWIDTH"]

GRID_PER_HALFWIDTH = 4  # auxiliary grid squares per kernel half-width
# Cap on the auxiliary grid (rectangles): a narrow kernel on a large box would otherwise
# make a grid whose zeroing and product dominate the update (2.3 million rectangles and
# 0.5 s for a 2 d kernel on the 8 m x 4 m box at 146,000 disks); above the cap the grid
# is coarsened, trading quadrature accuracy for time.
MAX_GRID_CELLS = 600_000


@nb.njit(cache=True, inline="always")
def _cdf(u):
    """Cumulative biweight on [-1, 1] (0 below, 1 above)."""
    if u <= -1.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    u2 = u * u
    return 0.5 + (15.0 / 16.0) * u * (1.0 - (2.0 / 3.0) * u2 + 0.2 * u2 * u2)


@nb.njit(cache=True)
def _clip_area(px, pz, n, xlo, xhi, zlo, zhi):
    """Area of the polygon (px, pz)[:n] clipped to the rectangle (Sutherland-Hodgman)."""
    ax = np.empty(12)
    az = np.empty(12)
    bx = np.empty(12)
    bz = np.empty(12)
    for k in range(n):
        ax[k] = px[k]
        az[k] = pz[k]
    m = n
    for side in range(4):
        if m == 0:
            return 0.0
        q = 0
        for k in range(m):
            cx, cz = ax[k], az[k]
            k2 = k + 1 if k + 1 < m else 0
            dx, dz = ax[k2], az[k2]
            if side == 0:
                ci, di = cx >= xlo, dx >= xlo
            elif side == 1:
                ci, di = cx <= xhi, dx <= xhi
            elif side == 2:
                ci, di = cz >= zlo, dz >= zlo
            else:
                ci, di = cz <= zhi, dz <= zhi
            if ci:
                bx[q] = cx
                bz[q] = cz
                q += 1
            if ci != di:
                if side == 0:
                    t = (xlo - cx) / (dx - cx)
                elif side == 1:
                    t = (xhi - cx) / (dx - cx)
                elif side == 2:
                    t = (zlo - cz) / (dz - cz)
                else:
                    t = (zhi - cz) / (dz - cz)
                bx[q] = cx + t * (dx - cx)
                bz[q] = cz + t * (dz - cz)
                q += 1
        for k in range(q):
            ax[k] = bx[k]
            az[k] = bz[k]
        m = q
    a = 0.0
    for k in range(m):
        k2 = k + 1 if k + 1 < m else 0
        a += ax[k] * az[k2] - ax[k2] * az[k]
    return 0.5 * abs(a)


@nb.njit(cache=True)
def _grid_overlaps(tx, tz, x0, z0, sx, sz, nx, nz, cap):
    """(triangle, grid square, overlap area) for every overlapping pair."""
    rows = np.empty(cap, dtype=np.int64)
    cols = np.empty(cap, dtype=np.int64)
    vals = np.empty(cap)
    px = np.empty(3)
    pz = np.empty(3)
    k = 0
    for t in range(tx.shape[0]):
        for v in range(3):
            px[v] = tx[t, v]
            pz[v] = tz[t, v]
        i0 = max(int(np.floor((px.min() - x0) / sx)), 0)
        i1 = min(int(np.floor((px.max() - x0) / sx)), nx - 1)
        j0 = max(int(np.floor((pz.min() - z0) / sz)), 0)
        j1 = min(int(np.floor((pz.max() - z0) / sz)), nz - 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                a = _clip_area(px, pz, 3, x0 + i * sx, x0 + (i + 1) * sx,
                               z0 + j * sz, z0 + (j + 1) * sz)
                if a > 0.0:
                    if k == cap:
                        return rows, cols, vals, -1
                    rows[k] = t
                    cols[k] = j * nx + i
                    vals[k] = a
                    k += 1
    return rows[:k], cols[:k], vals[:k], k


@nb.njit(cache=True, inline="always")
def _fold(i, n):
    """Index of the grid column/row that receives square ``i`` mirrored at the box sides."""
    while i < 0 or i >= n:
        if i < 0:
            i = -1 - i
        else:
            i = 2 * n - 1 - i
    return i


@nb.njit(cache=True, inline="always")
def _weights(xp, lo, sx, n, inv_b, b, w, idx):
    """1D weights of a kernel centred at ``xp`` on the grid columns it reaches, folded at
    the grid sides (a mirror image); returns how many."""
    i0 = int(np.floor((xp - b - lo) / sx))
    i1 = int(np.floor((xp + b - lo) / sx))
    for a in range(i1 - i0 + 1):
        xa = lo + (i0 + a) * sx - xp
        w[a] = _cdf((xa + sx) * inv_b) - _cdf(xa * inv_b)
        idx[a] = _fold(i0 + a, n)
    return i1 - i0 + 1


@nb.njit(cache=True)
def _deposit(x, z, area, use, x0, z0, sx, sz, nx, nz, b, fdom, clear, xc, zc, rp):
    """Grid-rectangle solid area of the particles with ``use`` set (see module doc).

    The 1D weights are folded at the four sides of the grid (the box walls and the
    water table: an exact mirror image); a particle within ``b`` of the pipe wall
    (centre ``xc, zc``, radius ``rp``; ``rp <= 0``: no pipe) gets an image particle
    mirrored across the wall (at radius ``2 rp - rho``); the in-domain parts of the
    particle's and its image's kernels (``fdom``: domain fraction of each rectangle)
    are then renormalised to the particle's area.  ``clear`` marks the rectangles from
    which a kernel meets neither a grid side nor the pipe (the fast path).
    Returns the grid array and a mask of particles none of whose kernel met the domain
    (their area is given to the host cell by the caller)."""
    grid = np.zeros(nx * nz)
    missed = np.zeros(x.shape[0], dtype=np.bool_)
    mx = int(np.ceil(2.0 * b / sx)) + 2
    mz = int(np.ceil(2.0 * b / sz)) + 2
    wx = np.zeros(mx)
    wz = np.zeros(mz)
    ix = np.zeros(mx, dtype=np.int64)
    iz = np.zeros(mz, dtype=np.int64)
    vx = np.zeros(mx)
    vz = np.zeros(mz)
    jx = np.zeros(mx, dtype=np.int64)
    jz = np.zeros(mz, dtype=np.int64)
    inv_b = 1.0 / b
    for p in range(x.shape[0]):
        if not use[p]:
            continue
        ic = int(np.floor((x[p] - x0) / sx))
        jc = int(np.floor((z[p] - z0) / sz))
        if 0 <= ic < nx and 0 <= jc < nz and clear[jc * nx + ic]:
            i0 = int(np.floor((x[p] - b - x0) / sx))
            j0 = int(np.floor((z[p] - b - z0) / sz))
            ni = int(np.floor((x[p] + b - x0) / sx)) - i0 + 1
            nj = int(np.floor((z[p] + b - z0) / sz)) - j0 + 1
            for a in range(ni):
                xa = x0 + (i0 + a) * sx - x[p]
                wx[a] = _cdf((xa + sx) * inv_b) - _cdf(xa * inv_b)
            for c in range(nj):
                zq = z0 + (j0 + c) * sz - z[p]
                fz = area[p] * (_cdf((zq + sz) * inv_b) - _cdf(zq * inv_b))
                row = (j0 + c) * nx + i0
                for a in range(ni):
                    grid[row + a] += fz * wx[a]
            continue
        ni = _weights(x[p], x0, sx, nx, inv_b, b, wx, ix)
        nj = _weights(z[p], z0, sz, nz, inv_b, b, wz, iz)
        tot = 0.0
        for c in range(nj):
            acc = 0.0
            for a in range(ni):
                acc += wx[a] * fdom[iz[c] * nx + ix[a]]
            tot += wz[c] * acc
        mi = 0
        mj = 0
        if rp > 0.0:
            dx = x[p] - xc
            dz = z[p] - zc
            rho = np.sqrt(dx * dx + dz * dz)
            if rho > 0.0 and rho - rp < b:
                sc = (2.0 * rp - rho) / rho
                mi = _weights(xc + dx * sc, x0, sx, nx, inv_b, b, vx, jx)
                mj = _weights(zc + dz * sc, z0, sz, nz, inv_b, b, vz, jz)
                for c in range(mj):
                    acc = 0.0
                    for a in range(mi):
                        acc += vx[a] * fdom[jz[c] * nx + jx[a]]
                    tot += vz[c] * acc
        if not tot > 1e-12:
            missed[p] = True
            continue
        f = area[p] / tot
        for c in range(nj):
            fz = f * wz[c]
            for a in range(ni):
                g = iz[c] * nx + ix[a]
                grid[g] += fz * wx[a] * fdom[g]
        for c in range(mj):
            fz = f * vz[c]
            for a in range(mi):
                g = jz[c] * nx + jx[a]
                grid[g] += fz * vx[a] * fdom[g]
    return grid, missed


def triangle_rect_overlaps(tx, tz, x0, z0, sx, sz, nx, nz):
    """Sparse (n_triangles x nx*nz) matrix of exact triangle / grid-rectangle overlap areas."""
    tx = np.ascontiguousarray(tx, dtype=float)
    tz = np.ascontiguousarray(tz, dtype=float)
    span = ((np.ceil((tx.max(1) - tx.min(1)) / sx) + 2)
            * (np.ceil((tz.max(1) - tz.min(1)) / sz) + 2))
    cap = int(span.sum()) + 16
    rows, cols, vals, k = _grid_overlaps(tx, tz, float(x0), float(z0), float(sx), float(sz),
                                         int(nx), int(nz), cap)
    if k < 0:  # pragma: no cover - the bound above is an upper bound
        raise RuntimeError("overlap buffer too small")
    return sp.csr_matrix((vals, (rows, cols)), shape=(tx.shape[0], nx * nz))


class KernelSolidFraction:
    """Kernel-smoothed solid area per fluid cell (see module doc).

    Parameters
    ----------
    vertices : (nv, 2) ndarray
    triangles : (nc, 3) int ndarray
    width : float
        Side of the kernel's square support (m), e.g. 8 mean diameters.
    grid_per_halfwidth : int
        Auxiliary grid squares per kernel half-width (quadrature resolution).
    pipe : (xc, zc, rp), optional
        The pipe, across whose wall disks near it are mirrored.
    max_grid_cells : int or None
        Coarsen the grid beyond ``grid_per_halfwidth`` to at most this many rectangles
        (None: no cap).
    """

    def __init__(self, vertices, triangles, width, grid_per_halfwidth=GRID_PER_HALFWIDTH,
                 pipe=None, max_grid_cells=MAX_GRID_CELLS):
        if not (width > 0 and np.isfinite(width)):
            raise ValueError(f"kernel width {width!r} must be a positive length (m)")
        v = np.asarray(vertices, dtype=float)
        t = np.asarray(triangles, dtype=np.int64)
        self.width = float(width)
        self.b = 0.5 * self.width
        s = self.b / int(grid_per_halfwidth)
        lo, hi = v.min(axis=0), v.max(axis=0)
        if max_grid_cells:
            s = max(s, float(np.sqrt(np.prod(hi - lo) / max_grid_cells)))
        # The grid spans the mesh's bounding box exactly (the box walls and the water
        # table), so folding the weights at its sides is an exact mirror at those walls.
        self.x0, self.z0 = float(lo[0]), float(lo[1])
        self.nx = max(int(np.ceil((hi[0] - lo[0]) / s)), 1)
        self.nz = max(int(np.ceil((hi[1] - lo[1]) / s)), 1)
        self.sx = float(hi[0] - lo[0]) / self.nx
        self.sz = float(hi[1] - lo[1]) / self.nz
        ov = triangle_rect_overlaps(v[t, 0], v[t, 1], self.x0, self.z0, self.sx, self.sz,
                                    self.nx, self.nz)
        dom = np.asarray(ov.sum(axis=0)).ravel()          # domain area in each rectangle
        frac = dom / (self.sx * self.sz)
        # Round-off of the clipping: a rectangle inside the domain counts as whole.
        self.fdom = np.where(frac > 1.0 - 1e-9, 1.0, np.clip(frac, 0.0, 1.0))
        self.pipe = (0.0, 0.0, 0.0) if pipe is None else tuple(float(v) for v in pipe)
        self.clear = self._clear_rectangles()
        inv = np.zeros_like(dom)
        inv[dom > 0] = 1.0 / dom[dom > 0]
        # Columns sum to 1 where a rectangle meets the domain: solid is conserved.
        self.to_cells = sp.csr_matrix(ov @ sp.diags(inv))
        self.n_cells = t.shape[0]

    def _clear_rectangles(self):
        """Rectangles from which a kernel (plus one rectangle of slack) reaches neither a
        grid side, nor a rectangle outside the domain, nor the pipe wall."""
        from scipy.ndimage import binary_dilation
        mi = int(np.ceil(self.b / self.sx)) + 2
        mj = int(np.ceil(self.b / self.sz)) + 2
        bad = (self.fdom < 1.0).reshape(self.nz, self.nx)
        bad = np.pad(bad, ((mj, mj), (mi, mi)), constant_values=True)
        bad = binary_dilation(bad, structure=np.ones((2 * mj + 1, 2 * mi + 1), dtype=bool))
        clear = ~bad[mj:-mj, mi:-mi]
        xc, zc, rp = self.pipe
        if rp > 0:
            cx = self.x0 + (np.arange(self.nx) + 0.5) * self.sx
            cz = self.z0 + (np.arange(self.nz) + 0.5) * self.sz
            rho = np.hypot(cx[None, :] - xc, cz[:, None] - zc)
            clear &= rho - rp > self.b + 2.0 * max(self.sx, self.sz)
        return np.ascontiguousarray(clear).ravel()

    def solid_area(self, x, z, r, host):
        """Solid area (m^2) in each cell from the particles whose ``host`` cell is >= 0."""
        x = np.ascontiguousarray(x, dtype=float)
        z = np.ascontiguousarray(z, dtype=float)
        r = np.asarray(r, dtype=float)
        area = np.ascontiguousarray(np.pi * r * r)
        use = np.ascontiguousarray(host >= 0)
        grid, missed = _deposit(x, z, area, use, self.x0, self.z0, self.sx, self.sz,
                                self.nx, self.nz, self.b, self.fdom, self.clear, *self.pipe)
        solid = self.to_cells @ grid
        if missed.any():
            solid += np.bincount(host[missed], weights=area[missed], minlength=self.n_cells)
        return solid
