"""Neighbour lists: cell binning, spatial sort, half Verlet lists with a skin.

A rebuild (i) drops dead particles and sorts the living ones by cell, so that particles
close in space are close in memory; (ii) builds a half list (each pair once, stored at the
lower index) of pairs closer than ``Ra + Rb + skin`` in CSR form; (iii) carries the
contact history (shear force, rolling moment) of every surviving pair over by the pair's
identity (the rolling moment's sign turned where the pair's index order swapped); (iv)
builds the reverse index used to gather forces without write races; and (v) does the same for particle-wall pairs closer than ``R + skin``.

The lists are data (index arrays plus reference positions); ``kernels.advance`` reports
when any particle or wall has moved more than half the skin since the last rebuild.
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .geometry import within_reach


@nb.njit(cache=True)
def cell_sort(x, z, alive, xmin, zmin, cell, ncx, ncz):
    """Counting sort of the living particles by cell (row-major in z, then x).

    Returns ``order`` (new index -> old index), ``cell_start`` (CSR offsets of the new
    order into ``ncx * ncz`` cells) and the cell of each particle in the new order.
    Positions outside the grid are clamped onto its border cells, which keeps the
    neighbour relation (clamping is 1-Lipschitz) at the cost of denser border cells.
    """
    n = x.shape[0]
    ncell = ncx * ncz
    counts = np.zeros(ncell + 1, np.int64)
    cid = np.empty(n, np.int64)
    n_alive = 0
    for i in range(n):
        if not alive[i]:
            cid[i] = -1
            continue
        cx = int((x[i] - xmin) / cell)
        cz = int((z[i] - zmin) / cell)
        cx = min(max(cx, 0), ncx - 1)
        cz = min(max(cz, 0), ncz - 1)
        c = cz * ncx + cx
        cid[i] = c
        counts[c + 1] += 1
        n_alive += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    cell_start = counts.copy()
    fill = counts[:ncell].copy()
    order = np.empty(n_alive, np.int64)
    new_cell = np.empty(n_alive, np.int64)
    for i in range(n):
        c = cid[i]
        if c < 0:
            continue
        order[fill[c]] = i
        new_cell[fill[c]] = c
        fill[c] += 1
    return order, cell_start, new_cell


@nb.njit(parallel=True, cache=True)
def _scan_pairs(x, z, r, cell_of, cell_start, ncx, ncz, skin, fill, counts, nb_start, nb_j):
    """One pass over the 3 x 3 cell stencil of every particle: with ``fill`` False count
    each particle's partners into ``counts``, with ``fill`` True write them into ``nb_j``
    at ``nb_start`` (the same scan both times, so counts and contents agree)."""
    n = x.shape[0]
    for a in nb.prange(n):
        c = cell_of[a]
        cz0 = c // ncx
        cx0 = c - cz0 * ncx
        k = nb_start[a] if fill else 0
        for dz in range(-1, 2):
            czz = cz0 + dz
            if czz < 0 or czz >= ncz:
                continue
            for dx in range(-1, 2):
                cxx = cx0 + dx
                if cxx < 0 or cxx >= ncx:
                    continue
                cc = czz * ncx + cxx
                for b in range(max(cell_start[cc], a + 1), cell_start[cc + 1]):
                    cut = r[a] + r[b] + skin
                    ddx = x[b] - x[a]
                    ddz = z[b] - z[a]
                    if ddx * ddx + ddz * ddz < cut * cut:
                        if fill:
                            nb_j[k] = b
                        k += 1
        if not fill:
            counts[a] = k


@nb.njit(parallel=True, cache=True)
def _transfer_pair_history(order, nb_start, nb_j, old_start, old_j, old_hist, old_out, hist, out):
    n = nb_start.shape[0] - 1
    for a in nb.prange(n):
        oa = order[a]
        for k in range(nb_start[a], nb_start[a + 1]):
            ob = order[nb_j[k]]
            o1 = min(oa, ob)
            o2 = max(oa, ob)
            # The rolling moment is stored as the moment on the second body, from the
            # relative spin w_b - w_a: a pair whose index order swapped carries it with the
            # opposite sign. The shear force is symmetric under the swap (normal and
            # tangent both turn) and carries as it is. The force output (on the second
            # body, torques on first and second) turns and swaps likewise; it is carried
            # so that a contact the next step does not recompute (two still bodies) keeps
            # its force.
            same = oa < ob
            roll_sign = 1.0 if same else -1.0
            hist[k, 0] = 0.0
            hist[k, 1] = 0.0
            out[k, 0] = 0.0
            out[k, 1] = 0.0
            out[k, 2] = 0.0
            out[k, 3] = 0.0
            for q in range(old_start[o1], old_start[o1 + 1]):
                if old_j[q] == o2:
                    hist[k, 0] = old_hist[q, 0]
                    hist[k, 1] = roll_sign * old_hist[q, 1]
                    if same:
                        out[k, 0] = old_out[q, 0]
                        out[k, 1] = old_out[q, 1]
                        out[k, 2] = old_out[q, 2]
                        out[k, 3] = old_out[q, 3]
                    else:
                        out[k, 0] = -old_out[q, 0]
                        out[k, 1] = -old_out[q, 1]
                        out[k, 2] = old_out[q, 3]
                        out[k, 3] = old_out[q, 2]
                    break


@nb.njit(cache=True)
def _reverse_index(n, nb_j):
    """CSR of the slots where each particle is the second body, in slot order."""
    nslot = nb_j.shape[0]
    rv_start = np.zeros(n + 1, np.int64)
    for k in range(nslot):
        rv_start[nb_j[k] + 1] += 1
    for i in range(n):
        rv_start[i + 1] += rv_start[i]
    fill = rv_start[:n].copy()
    rv_k = np.empty(nslot, np.int64)
    for k in range(nslot):
        b = nb_j[k]
        rv_k[fill[b]] = k
        fill[b] += 1
    return rv_start, rv_k


@nb.njit(parallel=True, cache=True)
def _count_wall_pairs(x, z, r, wkind, wgeom, skin, counts):
    n = x.shape[0]
    nw = wkind.shape[0]
    for p in nb.prange(n):
        cnt = 0
        for iw in range(nw):
            if within_reach(wkind[iw], wgeom[iw], x[p], z[p], r[p] + skin):
                cnt += 1
        counts[p] = cnt


@nb.njit(parallel=True, cache=True)
def _fill_wall_pairs(x, z, r, wkind, wgeom, skin, order, ws_start, ws_p, ws_wall, ws_hist, ws_out,
                     old_ws_start, old_ws_wall, old_ws_hist, old_ws_out):
    n = x.shape[0]
    nw = wkind.shape[0]
    for p in nb.prange(n):
        k = ws_start[p]
        op = order[p]
        for iw in range(nw):
            if within_reach(wkind[iw], wgeom[iw], x[p], z[p], r[p] + skin):
                ws_wall[k] = iw
                ws_p[k] = p
                ws_hist[k, 0] = 0.0
                ws_hist[k, 1] = 0.0
                ws_out[k, 0] = 0.0
                ws_out[k, 1] = 0.0
                ws_out[k, 2] = 0.0
                for q in range(old_ws_start[op], old_ws_start[op + 1]):
                    if old_ws_wall[q] == iw:
                        ws_hist[k, 0] = old_ws_hist[q, 0]
                        ws_hist[k, 1] = old_ws_hist[q, 1]
                        ws_out[k, 0] = old_ws_out[q, 0]
                        ws_out[k, 1] = old_ws_out[q, 1]
                        ws_out[k, 2] = old_ws_out[q, 2]
                        break
                k += 1


def _csr_from_counts(counts: np.ndarray) -> np.ndarray:
    start = np.zeros(counts.shape[0] + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    return start


def build_pairs(x, z, r, cell_of, cell_start, ncx, ncz, skin):
    """Half neighbour list in CSR form: ``(nb_start, nb_j)`` with ``nb_j > a``."""
    n = x.shape[0]
    counts = np.empty(n, np.int64)
    unused_j = np.empty(0, np.int32)
    _scan_pairs(x, z, r, cell_of, cell_start, ncx, ncz, skin, False, counts,
                np.zeros(n + 1, np.int64), unused_j)
    nb_start = _csr_from_counts(counts)
    nb_j = np.empty(nb_start[-1], np.int32)
    _scan_pairs(x, z, r, cell_of, cell_start, ncx, ncz, skin, True, counts, nb_start, nb_j)
    return nb_start, nb_j


def transfer_pair_history(order, nb_start, nb_j, old_start, old_j, old_hist, old_out):
    """History ``(n_slots, 2)`` and force output ``(n_slots, 4)`` for the new list,
    carried over by pair identity."""
    hist = np.empty((nb_j.shape[0], 2))
    out = np.empty((nb_j.shape[0], 4))
    _transfer_pair_history(order, nb_start, nb_j, old_start, old_j, old_hist, old_out, hist, out)
    return hist, out


def reverse_index(n, nb_j):
    return _reverse_index(n, nb_j)


def build_wall_pairs(x, z, r, wkind, wgeom, skin, order, old_ws_start, old_ws_wall, old_ws_hist,
                     old_ws_out):
    """Particle-wall candidate list (CSR by particle, plus each slot's particle) with
    history and force output carried by (particle, wall)."""
    n = x.shape[0]
    counts = np.empty(n, np.int64)
    _count_wall_pairs(x, z, r, wkind, wgeom, skin, counts)
    ws_start = _csr_from_counts(counts)
    m = ws_start[-1]
    ws_wall = np.empty(m, np.int32)
    ws_p = np.empty(m, np.int64)
    ws_hist = np.empty((m, 2))
    ws_out = np.empty((m, 3))
    _fill_wall_pairs(x, z, r, wkind, wgeom, skin, order, ws_start, ws_p, ws_wall, ws_hist, ws_out,
                     old_ws_start, old_ws_wall, old_ws_hist, old_ws_out)
    return ws_start, ws_p, ws_wall, ws_hist, ws_out


def brute_force_pairs(x, z, r, skin):
    """All pairs closer than ``Ra + Rb + skin`` (reference for tests), as a set of tuples."""
    dx = x[:, None] - x[None, :]
    dz = z[:, None] - z[None, :]
    cut = r[:, None] + r[None, :] + skin
    a, b = np.nonzero(np.triu(dx * dx + dz * dz < cut * cut, k=1))
    return set(zip(a.tolist(), b.tolist()))
