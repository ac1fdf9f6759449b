"""A prescribed conductivity field given as horizontal layers, averaged over the cells.

A user who knows the soil is layered gives layers ``(z_bottom, z_top, multiplier)``;
the conductivity of a fluid cell is multiplied by the **area-weighted mean** of the
multipliers over the cell (the exact area of the triangle in each layer, by clipping),
not by the value at its centre.  A cell cut by an interface then carries the conductance
of both layers in proportion to its area in each, so a permeable layer keeps its flux
when the interface runs along the flow (parallel layers), where a centre value makes the
cut cells alternate between the two layers and the harmonic face mean narrows the
permeable layer (measured: 3.6 % too little flux at cells of 1/50 of the domain).
Across the flow (series layers) the cut cells form a thin band whose resistance the
arithmetic mean underestimates: measured at a 100x contrast and cells of 1/50 of the
domain, the area-weighted cell value alone carries 0.3 % too little flux along the
layers but 1.6 % too much across them (a harmonic cell mean: exact across, 2.4 % too
little along).  No single cell value is right for both, so the fluxes use face values
of the multiplier computed from the layers themselves (``layered_face_multiplier``):
on a face of unit normal ``n = (n_x, n_z)``, ``M_f = n_x^2 A_f + n_z^2 H_f`` with ``A_f``
the mean of the multiplier along the face (exact for flow along the layers, where the
tangential gradient is continuous) and ``H_f`` the harmonic mean along the segment
joining the two cell centres (exact for flow across them, where the normal flux is
continuous).  Measured on the same test: 0.5 % and 0.6 %.  The cell value (for the
reported conductivity and Darcy flux) stays the area-weighted mean.
"""
from __future__ import annotations

import numpy as np

from .kernel import _clip_area

__all__ = ["layer_area_fraction", "layered_multiplier", "layered_face_multiplier", "check_layers",
           "combine_layers"]

_BIG = 1e30


def layer_area_fraction(vertices, triangles, z_bottom, z_top):
    """Fraction of each triangle's area with ``z_bottom <= z <= z_top`` (exact)."""
    v = np.asarray(vertices, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    tx, tz = v[t, 0], v[t, 1]
    area = 0.5 * np.abs((tx[:, 1] - tx[:, 0]) * (tz[:, 2] - tz[:, 0])
                        - (tx[:, 2] - tx[:, 0]) * (tz[:, 1] - tz[:, 0]))
    out = np.empty(t.shape[0])
    for c in range(t.shape[0]):
        out[c] = _clip_area(tx[c].copy(), tz[c].copy(), 3, -_BIG, _BIG,
                            float(z_bottom), float(z_top))
    return np.clip(out / area, 0.0, 1.0)


def check_layers(layers):
    """Layers as a list of float triples, checked (z_bottom < z_top, multiplier > 0,
    no overlap)."""
    layers = [tuple(float(v) for v in layer) for layer in layers]
    for layer in layers:
        if len(layer) != 3:
            raise ValueError(f"layer {layer}: need (z_bottom, z_top, multiplier)")
        a, b, m = layer
        if not (np.isfinite(a) and np.isfinite(b) and b > a and m > 0 and np.isfinite(m)):
            raise ValueError(f"layer ({a}, {b}, {m}): need z_bottom < z_top and a multiplier > 0")
    spans = sorted((a, b) for a, b, _ in layers)
    for (a0, b0), (a1, b1) in zip(spans, spans[1:]):
        if a1 < b0:
            raise ValueError(f"layers ({a0}, {b0}) and ({a1}, {b1}) overlap")
    return layers


def combine_layers(a, b):
    """The product of two sets of layers (each disjoint; multiplier 1 outside them) as
    one disjoint set: every band between consecutive breakpoints of either, where
    either has a layer, with the product of their multipliers."""
    a, b = check_layers(a), check_layers(b)
    zs = sorted({v for lay in (a, b) for lo, hi, _ in lay for v in (lo, hi)})
    out = []
    for lo, hi in zip(zs, zs[1:]):
        mid = 0.5 * (lo + hi)
        inside = [m for lay in (a, b) for z0, z1, m in lay if z0 < mid < z1]
        if inside:
            out.append((lo, hi, float(np.prod(inside))))
    return out


def _profile(layers, zlo, zhi):
    """Breakpoints, the multiplier between them, and its running integrals of m and 1/m."""
    zs = sorted({zlo, zhi} | {min(max(v, zlo), zhi) for a, b, _ in layers for v in (a, b)})
    zs = np.array(zs)
    mid = 0.5 * (zs[1:] + zs[:-1])
    m = np.ones(mid.size)
    for a, b, mult in layers:
        m[(mid > a) & (mid < b)] = mult
    dz = np.diff(zs)
    C = np.concatenate([[0.0], np.cumsum(dz * m)])
    R = np.concatenate([[0.0], np.cumsum(dz / m)])
    return zs, m, C, R


def _value_at(z, zs, m):
    k = np.clip(np.searchsorted(zs, z, side="right") - 1, 0, m.size - 1)
    return m[k]


def _mean_between(za, zb, zs, F, zs_m, m, harmonic):
    """Mean (or harmonic mean) of the profile between za and zb; the point value where
    they coincide."""
    dz = zb - za
    flat = np.abs(dz) <= 1e-9 * max(1.0, float(np.ptp(zs)))
    dF = np.interp(zb, zs, F) - np.interp(za, zs, F)
    safe = np.where(flat, 1.0, dz)
    mean = dF / safe
    if harmonic:
        mean = 1.0 / np.where(flat, 1.0, mean)
    return np.where(flat, _value_at(0.5 * (za + zb), zs_m, m), mean)


def layered_face_multiplier(fluid, layers):
    """Face multiplier ``n_x^2 A_f + n_z^2 H_f`` of horizontal layers (see module doc).

    ``fluid`` is a :class:`~leakdem.seepage.darcy.FluidMesh`; on a boundary face the
    segment runs from the cell centre to the face midpoint."""
    layers = check_layers(layers)
    z = fluid.vertices[:, 1]
    zs, m, C, R = _profile(layers, float(z.min()) - 1.0, float(z.max()) + 1.0)
    fv = np.asarray(fluid.mesh.faceVertexIDs)
    za, zb = fluid.vertices[fv[0], 1], fluid.vertices[fv[1], 1]
    A = _mean_between(za, zb, zs, C, zs, m, harmonic=False)
    c0, c1 = fluid.face_cells[:, 0], fluid.face_cells[:, 1]
    zP = fluid.cell_centres[c0, 1]
    zQ = np.where(c1 >= 0, fluid.cell_centres[np.maximum(c1, 0), 1], fluid.face_centres[:, 1])
    H = _mean_between(zP, zQ, zs, R, zs, m, harmonic=True)
    n = fluid.face_normals
    return n[:, 0] ** 2 * A + n[:, 1] ** 2 * H


def layered_multiplier(vertices, triangles, layers):
    """Area-weighted mean conductivity multiplier of each cell.

    Parameters
    ----------
    vertices : (nv, 2) ndarray
    triangles : (nc, 3) int ndarray
    layers : sequence of (z_bottom, z_top, multiplier)
        Non-overlapping horizontal layers (m, m, -); elsewhere the multiplier is 1.

    Returns
    -------
    (nc,) ndarray
        ``sum_l f_l m_l + (1 - sum_l f_l)`` with ``f_l`` the cell's area fraction in
        layer ``l``.
    """
    layers = check_layers(layers)
    n = np.asarray(triangles).shape[0]
    mean = np.zeros(n)
    covered = np.zeros(n)
    for a, b, m in layers:
        f = layer_area_fraction(vertices, triangles, a, b)
        mean += f * m
        covered += f
    return mean + np.clip(1.0 - covered, 0.0, 1.0)
