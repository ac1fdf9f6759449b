"""Contact fabric: orientation histograms, directional retention R = N/N0.

Definitions (paper Sec. 3.3.1; claims C6, C10 and C13 in the README)
-------------------------------------------
* Contact normal angle ``theta = atan2(nz, nx)`` in degrees, in [0, 360),
  measured anticlockwise from +x; 90 deg is vertical.
* A contact normal is a line, not an arrow (``n`` and ``-n`` describe the same
  contact; which particle is "i" is arbitrary). With ``symmetric=True``
  (default) each contact is therefore counted once at ``theta`` and once at
  ``theta + 180``: the rose is point-symmetric and the total count is twice
  the number of contacts. With ``symmetric=False`` each contact is counted
  once at its own ``theta``.
* Bins are ``bin_width`` = 5 deg wide. By default the edges sit at multiples
  of the width (bins [0, 5), [5, 10), ...) so the sector 0 +- 15 deg is exactly
  the six bins [345, 360) and [0, 15). With ``centred=True`` the bins are
  centred on multiples of the width ([-2.5, 2.5), ...), i.e. "sampled every
  5 deg", and the sector 0 +- 15 holds the seven bins centred on -15 ... 15.
  A bin belongs to a sector when its centre lies within +-half_width of the
  sector centre (inclusive).
* ``R = N / N0`` per bin against the reference (start of leakage) histogram;
  bins with ``N0 = 0`` give ``R = NaN`` and are left out of sector means.
* ``R_H`` = mean of R over the horizontal sectors 0 +- 15 and 180 +- 15 deg,
  ``R_V`` over the vertical sectors 90 +- 15 and 270 +- 15 deg (``how="mean"``,
  the paper's "sector means"); ``how="pooled"`` gives ``sum N / sum N0`` over
  the sector bins instead. ``Delta_HV = R_V - R_H``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = [
    "FabricChange",
    "contact_angles",
    "angle_histogram",
    "retention",
    "sector_bins",
    "sector_means",
    "fabric_change",
    "fabric_tensor",
]


class FabricChange(NamedTuple):
    """Directional contact retention between a reference and a current state.

    Attributes
    ----------
    edges : ndarray, shape (nbins + 1,)
        Bin edges (deg).
    centres : ndarray, shape (nbins,)
        Bin centres (deg), in [0, 360).
    counts, counts0 : ndarray of int, shape (nbins,)
        Current and reference counts per bin.
    R : ndarray, shape (nbins,)
        ``counts / counts0``; NaN where ``counts0 == 0``.
    R_H, R_V : float
        Horizontal- and vertical-sector retention.
    delta_HV : float
        ``R_V - R_H``.
    """

    edges: np.ndarray
    centres: np.ndarray
    counts: np.ndarray
    counts0: np.ndarray
    R: np.ndarray
    R_H: float
    R_V: float
    delta_HV: float


def contact_angles(nx, nz):
    """Contact-normal angles in degrees, in [0, 360).

    Parameters
    ----------
    nx, nz : array_like, shape (nc,)
        Unit contact normal components (need not be normalised exactly).

    Returns
    -------
    ndarray, shape (nc,)
        ``atan2(nz, nx)`` in degrees mapped to [0, 360).
    """
    nx = ck.as_1d("nx", nx)
    nz = ck.as_1d("nz", nz, size=nx.size)
    th = np.mod(np.degrees(np.arctan2(nz, nx)), 360.0)
    # mod of a tiny negative angle rounds to exactly 360.0
    th[th >= 360.0] -= 360.0
    return th


def _bins(bin_width, centred):
    bw = ck.positive("bin_width", bin_width)
    nb = 360.0 / bw
    if abs(nb - round(nb)) > 1e-9:
        raise ValueError(f"bin_width must divide 360 deg exactly; got {bin_width!r}")
    nb = int(round(nb))
    off = -0.5 * bw if centred else 0.0
    return bw, nb, off + bw * np.arange(nb + 1)


def angle_histogram(nx, nz, *, bin_width=5.0, symmetric=True, centred=False, mask=None,
                    cx=None, cz=None, region=None):
    """Histogram of contact-normal orientations.

    Parameters
    ----------
    nx, nz : array_like, shape (nc,)
        Contact normals.
    bin_width : float
        Bin width (deg); must divide 360.
    symmetric : bool
        Count each contact at both ``theta`` and ``theta + 180`` (module docstring).
    centred : bool
        Centre bins on multiples of ``bin_width`` instead of starting there.
    mask : ndarray of bool, shape (nc,), optional
        Contacts to include (e.g. ``fn > 0`` for force-carrying contacts only).
    cx, cz : array_like, shape (nc,), optional
        Contact points (m); needed with ``region``.
    region : sequence of 4 float, optional
        ``(xmin, xmax, zmin, zmax)`` (m): only contacts whose contact point
        lies in [xmin, xmax) x [zmin, zmax) are counted.

    Returns
    -------
    counts : ndarray of int, shape (nbins,)
        Counts per bin.
    edges : ndarray, shape (nbins + 1,)
        Bin edges (deg); with ``centred=True`` the first edge is negative and
        the first bin wraps round 0 deg.
    """
    th = contact_angles(nx, nz)
    sel = ck.bool_mask("mask", mask, th.size)
    if region is not None:
        if cx is None or cz is None:
            raise ValueError("region needs the contact points cx and cz; got None")
        r = ck.rect("region", region)
        cxa = ck.as_1d("cx", cx, size=th.size)
        cza = ck.as_1d("cz", cz, size=th.size)
        sel = sel & ck.in_rect(cxa, cza, r)
    bw, nb, edges = _bins(bin_width, centred)
    th = th[sel]
    if symmetric:
        th = np.concatenate([th, np.mod(th + 180.0, 360.0)])
    shift = 0.5 * bw if centred else 0.0
    idx = np.floor(np.mod(th + shift, 360.0) / bw).astype(np.int64)
    # an angle rounding to exactly 360 deg wraps to the first bin
    idx[idx >= nb] = 0
    return np.bincount(idx, minlength=nb), edges


def retention(counts, counts0):
    """Per-bin retention ``R = N / N0``; NaN where ``N0 == 0``.

    Parameters
    ----------
    counts, counts0 : array_like, same shape
        Current and reference counts.

    Returns
    -------
    ndarray of float
    """
    n = np.asarray(counts, dtype=float)
    n0 = np.asarray(counts0, dtype=float)
    if n.shape != n0.shape:
        raise ValueError(
            f"counts and counts0 must have the same shape; got {n.shape} and {n0.shape}"
        )
    out = np.full(n.shape, np.nan)
    ok = n0 > 0
    out[ok] = n[ok] / n0[ok]
    return out


def sector_bins(edges, centres_deg, half_width=15.0):
    """Boolean mask of the bins whose centre lies in any of the given sectors.

    Parameters
    ----------
    edges : array_like, shape (nbins + 1,)
        Bin edges (deg).
    centres_deg : sequence of float
        Sector centres (deg), e.g. ``(0, 180)`` for horizontal.
    half_width : float
        Sector half-width (deg), > 0.

    Returns
    -------
    ndarray of bool, shape (nbins,)
    """
    hw = ck.positive("half_width", half_width)
    e = np.asarray(edges, dtype=float)
    c = 0.5 * (e[1:] + e[:-1])
    sel = np.zeros(c.size, dtype=bool)
    for s in centres_deg:
        d = np.abs((c - float(s) + 180.0) % 360.0 - 180.0)
        sel |= d <= hw + 1e-9
    return sel


def sector_means(R, edges, *, half_width=15.0, horizontal=(0.0, 180.0),
                 vertical=(90.0, 270.0), how="mean", counts=None, counts0=None):
    """Sector retention ``R_H``, ``R_V`` and ``Delta_HV = R_V - R_H``.

    Parameters
    ----------
    R : array_like, shape (nbins,)
        Per-bin retention (NaN bins ignored).
    edges : array_like, shape (nbins + 1,)
        Bin edges (deg).
    half_width : float
        Sector half-width (deg), default 15.
    horizontal, vertical : sequence of float
        Sector centres (deg).
    how : {"mean", "pooled"}
        Mean of R over sector bins, or ``sum N / sum N0`` (needs ``counts``
        and ``counts0``).
    counts, counts0 : array_like, optional
        Counts for ``how="pooled"``.

    Returns
    -------
    R_H, R_V, delta_HV : float
        NaN where a sector has no reference contacts.
    """
    ck.choice("how", how, ("mean", "pooled"))
    R = np.asarray(R, dtype=float)
    h = sector_bins(edges, horizontal, half_width)
    v = sector_bins(edges, vertical, half_width)
    if h.size != R.size:
        raise ValueError(f"R must have len(edges) - 1 = {h.size} bins; got {R.size}")

    def agg(sel):
        if how == "mean":
            vals = R[sel]
            vals = vals[np.isfinite(vals)]
            return float(vals.mean()) if vals.size else np.nan
        if counts is None or counts0 is None:
            raise ValueError("how='pooled' needs counts and counts0; got None")
        n0 = float(np.asarray(counts0)[sel].sum())
        return float(np.asarray(counts)[sel].sum()) / n0 if n0 > 0 else np.nan

    rh, rv = agg(h), agg(v)
    return rh, rv, rv - rh


def fabric_change(nx, nz, nx0, nz0, *, cx=None, cz=None, cx0=None, cz0=None, region=None,
                  mask=None, mask0=None, bin_width=5.0, half_width=15.0, symmetric=True,
                  centred=False, how="mean"):
    """Retention ``R = N/N0`` per bin and the sector measures in one call.

    Parameters
    ----------
    nx, nz : array_like
        Current contact normals.
    nx0, nz0 : array_like
        Reference (start of leakage) contact normals.
    cx, cz, cx0, cz0 : array_like, optional
        Current and reference contact points (m), needed with ``region``.
    region : sequence of 4 float, optional
        Rectangle ``(xmin, xmax, zmin, zmax)`` (m) applied to both states.
    mask, mask0 : ndarray of bool, optional
        Contact selections for the current and reference state.
    bin_width, half_width : float
        Bin width and sector half-width (deg).
    symmetric, centred : bool
        See :func:`angle_histogram`.
    how : {"mean", "pooled"}
        See :func:`sector_means`.

    Returns
    -------
    FabricChange
    """
    n, edges = angle_histogram(nx, nz, bin_width=bin_width, symmetric=symmetric,
                               centred=centred, mask=mask, cx=cx, cz=cz, region=region)
    n0, _ = angle_histogram(nx0, nz0, bin_width=bin_width, symmetric=symmetric,
                            centred=centred, mask=mask0, cx=cx0, cz=cz0, region=region)
    R = retention(n, n0)
    rh, rv, d = sector_means(R, edges, half_width=half_width, how=how, counts=n, counts0=n0)
    centres = np.mod(0.5 * (edges[1:] + edges[:-1]), 360.0)
    return FabricChange(edges, centres, n, n0, R, rh, rv, d)


def fabric_tensor(nx, nz, *, mask=None, weights=None):
    """Second-order fabric tensor ``phi = <n (x) n>`` and its anisotropy.

    Parameters
    ----------
    nx, nz : array_like, shape (nc,)
        Contact normals.
    mask : ndarray of bool, optional
        Contacts to include.
    weights : array_like, optional
        Per-contact weights (e.g. ``fn`` for a force-weighted tensor).

    Returns
    -------
    phi : ndarray, shape (2, 2)
        Fabric tensor with unit trace (``[[xx, xz], [xz, zz]]``).
    a : float
        Anisotropy ``2 (l1 - l2)`` of the eigenvalues ``l1 >= l2`` (0 isotropic).
    theta_major : float
        Direction of the major principal fabric (deg, in [0, 180)).
    """
    nx = ck.as_1d("nx", nx)
    nz = ck.as_1d("nz", nz, size=nx.size)
    sel = ck.bool_mask("mask", mask, nx.size)
    w = np.ones(nx.size) if weights is None else ck.as_1d("weights", weights, size=nx.size)
    nrm = np.hypot(nx, nz)
    sel = sel & (nrm > 0)
    ux, uz, w = nx[sel] / nrm[sel], nz[sel] / nrm[sel], w[sel]
    if w.sum() <= 0:
        return np.full((2, 2), np.nan), np.nan, np.nan
    phi = np.array([[np.sum(w * ux * ux), np.sum(w * ux * uz)],
                    [np.sum(w * ux * uz), np.sum(w * uz * uz)]]) / w.sum()
    lam, vec = np.linalg.eigh(phi)
    theta = float(np.mod(np.degrees(np.arctan2(vec[1, 1], vec[0, 1])), 180.0))
    return phi, float(2.0 * (lam[1] - lam[0])), theta
