"""Ground-surface profile, settlement trough and pit size.

The surface height in an x bin is the top of the highest particle whose centre
lies in the bin, ``max(z + r)`` (``top_k=1``), or, more robustly against a
single protruding or bouncing grain, the mean of the ``top_k`` largest values.
Bins should be about two mean diameters wide so every bin holds a surface
grain. Empty bins give NaN.

Settlement ``s(x) = h0(x) - h(x)`` is positive downward (m).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = ["SurfaceProfile", "PitMetrics", "surface_profile", "settlement_profile",
           "pit_metrics"]


class SurfaceProfile(NamedTuple):
    """Initial and current surface heights on common x bins.

    Attributes
    ----------
    x : ndarray, shape (nb,)
        Bin centres (m).
    h0, h : ndarray, shape (nb,)
        Initial and current surface height (m); NaN for empty bins.
    s : ndarray, shape (nb,)
        Settlement ``h0 - h`` (m, positive down).
    """

    x: np.ndarray
    h0: np.ndarray
    h: np.ndarray
    s: np.ndarray


class PitMetrics(NamedTuple):
    """Size of the settlement trough.

    Attributes
    ----------
    s_max : float
        Maximum settlement (m); this is also the pit depth below the initial
        surface.
    x_max : float
        Bin centre of the maximum (m).
    threshold : float
        Settlement threshold defining the pit edge (m).
    x_left, x_right : float
        Pit edges (m): where the settlement falls below ``threshold`` on
        either side of ``x_max`` (linear interpolation between bin centres;
        the outermost bin centre if it never falls below).
    width : float
        ``x_right - x_left`` (m); 0 when ``s_max < threshold``.
    depth : float
        Same as ``s_max`` (m).
    area : float
        Settlement integrated across the pit, ``int s dx`` (m^2 per metre run,
        i.e. the lost surface volume per unit thickness).
    """

    s_max: float
    x_max: float
    threshold: float
    x_left: float
    x_right: float
    width: float
    depth: float
    area: float


def surface_profile(x, z, r, *, x_range, bin_width, alive=None, top_k=1):
    """Height of the top of the particle surface in x bins.

    Parameters
    ----------
    x, z, r : array_like, shape (np,)
        Particle centres and radii (m).
    x_range : (float, float)
        ``(xmin, xmax)`` (m) of the binned span.
    bin_width : float
        Target bin width (m); the number of bins is ``round(span / bin_width)``
        and the width is adjusted to fit the span exactly.
    alive : ndarray of bool, optional
        Particles to use (removed ones excluded).
    top_k : int
        Number of highest particle tops averaged per bin (>= 1).

    Returns
    -------
    xc : ndarray, shape (nb,)
        Bin centres (m).
    h : ndarray, shape (nb,)
        Surface height (m); NaN for bins with no particle.
    """
    x = ck.as_1d("x", x)
    z = ck.as_1d("z", z, size=x.size)
    r = ck.as_1d("r", r, size=x.size)
    alive = ck.bool_mask("alive", alive, x.size)
    try:
        x0, x1 = (float(v) for v in x_range)
    except (TypeError, ValueError):
        raise ValueError(f"x_range must be a pair (xmin, xmax) in m; got {x_range!r}") from None
    if not x0 < x1:
        raise ValueError(f"x_range must satisfy xmin < xmax; got {x_range!r}")
    bw = ck.positive("bin_width", bin_width)
    k = int(top_k)
    if k < 1 or k != top_k:
        raise ValueError(f"top_k must be an integer >= 1; got {top_k!r}")
    nb = max(1, int(round((x1 - x0) / bw)))
    edges = np.linspace(x0, x1, nb + 1)
    xc = 0.5 * (edges[1:] + edges[:-1])
    ib = np.floor((x - x0) / ((x1 - x0) / nb)).astype(np.int64)
    ok = alive & (ib >= 0) & (ib < nb)
    top = (z + r)[ok]
    ib = ib[ok]
    h = np.full(nb, np.nan)
    if top.size == 0:
        return xc, h
    # sort by bin, then by height descending, so each bin's top-k are its first k
    order = np.lexsort((-top, ib))
    ib, top = ib[order], top[order]
    start = np.searchsorted(ib, np.arange(nb), side="left")
    stop = np.searchsorted(ib, np.arange(nb), side="right")
    for b in np.nonzero(stop > start)[0]:
        h[b] = top[start[b]:min(stop[b], start[b] + k)].mean()
    return xc, h


def settlement_profile(x0, z0, x, z, r, *, x_range, bin_width, alive0=None, alive=None,
                       top_k=1):
    """Initial and current surface profile and the settlement between them.

    Parameters
    ----------
    x0, z0 : array_like, shape (np,)
        Initial particle centres (m), e.g. at the start of leakage.
    x, z : array_like, shape (np,)
        Current centres (m).
    r : array_like, shape (np,)
        Radii (m).
    x_range, bin_width, top_k
        As in :func:`surface_profile`.
    alive0, alive : ndarray of bool, optional
        Particles present initially / now.

    Returns
    -------
    SurfaceProfile
    """
    xc, h0 = surface_profile(x0, z0, r, x_range=x_range, bin_width=bin_width, alive=alive0,
                             top_k=top_k)
    _, h = surface_profile(x, z, r, x_range=x_range, bin_width=bin_width, alive=alive,
                           top_k=top_k)
    return SurfaceProfile(xc, h0, h, h0 - h)


def _crossing(x, s, i_in, i_out, thr):
    """x where s crosses thr between an inside bin and the adjacent outside bin."""
    a, b = s[i_in], s[i_out]
    if not (np.isfinite(a) and np.isfinite(b)) or a == b:
        return 0.5 * (x[i_in] + x[i_out])
    return x[i_in] + (a - thr) / (a - b) * (x[i_out] - x[i_in])


def pit_metrics(x, s, *, threshold=None, fraction=None):
    """Maximum settlement, its position, and the pit width and depth.

    The pit is the contiguous run of bins around the settlement maximum where
    ``s >= threshold``; NaN bins inside the run are bridged.

    Parameters
    ----------
    x : array_like, shape (nb,)
        Bin centres (m), increasing.
    s : array_like, shape (nb,)
        Settlement (m, positive down).
    threshold : float, optional
        Absolute settlement threshold for the pit edge (m), > 0, e.g. one mean
        particle diameter.
    fraction : float, optional
        Threshold as a fraction of ``s_max``, in (0, 1). Give at most one of
        ``threshold`` and ``fraction``; with neither, ``fraction=0.1``.

    Returns
    -------
    PitMetrics
        All NaN (width 0) if ``s`` has no finite value.
    """
    x = ck.as_1d("x", x)
    s = ck.as_1d("s", s, size=x.size)
    if threshold is not None and fraction is not None:
        raise ValueError(
            f"give threshold or fraction, not both; got threshold={threshold!r}, "
            f"fraction={fraction!r}"
        )
    fin = np.isfinite(s)
    if not fin.any():
        return PitMetrics(np.nan, np.nan, np.nan, np.nan, np.nan, 0.0, np.nan, 0.0)
    imax = int(np.nanargmax(s))
    smax = float(s[imax])
    if threshold is not None:
        thr = ck.positive("threshold", threshold)
    else:
        fr = 0.1 if fraction is None else ck.fraction("fraction", fraction, open_low=True,
                                                      open_high=True)
        thr = fr * smax
    if smax < thr or smax <= 0:
        return PitMetrics(smax, float(x[imax]), thr, np.nan, np.nan, 0.0, smax, 0.0)
    below = fin & (s < thr)
    il = imax
    while il - 1 >= 0 and not below[il - 1]:
        il -= 1
    ir = imax
    while ir + 1 < x.size and not below[ir + 1]:
        ir += 1
    xl = _crossing(x, s, il, il - 1, thr) if il > 0 else float(x[0])
    xr = _crossing(x, s, ir, ir + 1, thr) if ir < x.size - 1 else float(x[-1])
    seg = slice(il, ir + 1)
    xs, ss = x[seg], s[seg]
    ok = np.isfinite(ss)
    area = float(np.trapezoid(np.clip(ss[ok], 0, None), xs[ok])) if ok.sum() > 1 else 0.0
    return PitMetrics(smax, float(x[imax]), thr, float(xl), float(xr), float(xr - xl), smax,
                      area)
