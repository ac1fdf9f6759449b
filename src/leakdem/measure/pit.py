"""Pit outline and side-wall angles of the inverted-cone collapse pit (claim C14).

Method
------
From a surface profile ``h(x)`` (see :mod:`leakdem.measure.surface`):

1. the pit bottom is the lowest finite bin, ``h_min`` (optionally searched
   only within ``axis_window`` of ``x_axis``);
2. on each side the rim level ``h_ref`` is the given value or, by default, the
   highest surface on that side; the side's depth is ``d = h_ref - h_min``;
3. walking outward from the bottom, the flank is the run of bins before the
   surface first reaches ``h_min + hi * d``; of these, the bins with
   ``h >= h_min + lo * d`` are fitted (default 20 % - 80 % of the depth, which
   leaves out the rounded bottom and the rim);
4. a straight line is fitted by total least squares (orthogonal regression,
   so the result does not depend on whether the flank is steep or shallow)
   and its angle to the horizontal is reported in degrees, with the RMS
   perpendicular residual (m).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = ["Flank", "PitFlanks", "fit_line_tls", "flank_angles", "pit_outline"]


class Flank(NamedTuple):
    """A straight-line fit to one pit flank.

    Attributes
    ----------
    angle : float
        Angle of the fitted line to the horizontal (deg, in [0, 90]); NaN
        when fewer than 2 points were available.
    slope : float
        ``dz/dx`` of the fitted line (negative on the left flank of a pit).
    intercept : float
        ``z`` of the fitted line at ``x = 0`` (m); NaN for a vertical line.
    rms : float
        RMS perpendicular distance of the points from the line (m).
    n : int
        Number of points fitted.
    x, z : ndarray
        The fitted points (m).
    """

    angle: float
    slope: float
    intercept: float
    rms: float
    n: int
    x: np.ndarray
    z: np.ndarray


class PitFlanks(NamedTuple):
    """Both flank fits and the pit geometry used for them.

    Attributes
    ----------
    left, right : Flank
    angle_mean : float
        Mean of the two flank angles (deg); the available one if only one fits.
    x_bottom, z_bottom : float
        Pit bottom (m).
    depth_left, depth_right : float
        Rim height above the bottom on each side (m).
    """

    left: Flank
    right: Flank
    angle_mean: float
    x_bottom: float
    z_bottom: float
    depth_left: float
    depth_right: float


def fit_line_tls(x, z):
    """Total-least-squares straight line through points.

    Parameters
    ----------
    x, z : array_like, shape (n,)
        Points (m).

    Returns
    -------
    angle : float
        Angle to the horizontal (deg, [0, 90]); NaN if ``n < 2``.
    slope, intercept : float
        ``z = slope * x + intercept`` (inf / NaN for a vertical line).
    rms : float
        RMS perpendicular residual (m).
    """
    x = ck.as_1d("x", x)
    z = ck.as_1d("z", z, size=x.size)
    if x.size < 2:
        return np.nan, np.nan, np.nan, np.nan
    xm, zm = x.mean(), z.mean()
    A = np.column_stack([x - xm, z - zm])
    _, sv, vt = np.linalg.svd(A, full_matrices=False)
    dx, dz = vt[0]
    angle = float(np.degrees(np.arctan2(abs(dz), abs(dx))))
    rms = float(sv[-1] / np.sqrt(x.size)) if sv.size > 1 else 0.0
    if dx == 0:
        return angle, np.inf, np.nan, rms
    slope = float(dz / dx)
    return angle, slope, float(zm - slope * xm), rms


def _flank(x, h, ib, step, hmin, d, lo, hi):
    idx = []
    k = ib + step
    while 0 <= k < x.size:
        if np.isfinite(h[k]):
            if h[k] >= hmin + hi * d:
                break
            if h[k] >= hmin + lo * d:
                idx.append(k)
        k += step
    idx = np.array(sorted(idx), dtype=np.int64)
    px, pz = x[idx], h[idx]
    angle, slope, icpt, rms = fit_line_tls(px, pz)
    return Flank(angle, slope, icpt, rms, int(idx.size), px, pz)


def flank_angles(x, h, *, h_ref=None, lo=0.2, hi=0.8, x_axis=None, axis_window=None):
    """Angles of the two pit flanks to the horizontal.

    Parameters
    ----------
    x : array_like, shape (nb,)
        Bin centres (m), increasing.
    h : array_like, shape (nb,)
        Surface height (m); NaN bins are skipped.
    h_ref : float or (float, float), optional
        Rim level (m) for both sides or ``(left, right)``; default: the
        highest surface on each side of the bottom. Passing the initial
        surface level is usually the most stable choice.
    lo, hi : float
        Fraction of the depth bounding the fitted part of each flank,
        ``0 <= lo < hi <= 1``.
    x_axis : float, optional
        Pit axis (m); with ``axis_window`` the bottom is searched only within
        ``|x - x_axis| <= axis_window``.
    axis_window : float, optional
        Half-width of that search (m).

    Returns
    -------
    PitFlanks
    """
    x = ck.as_1d("x", x)
    h = ck.as_1d("h", h, size=x.size)
    lo = ck.fraction("lo", lo)
    hi = ck.fraction("hi", hi)
    if not lo < hi:
        raise ValueError(f"lo must be < hi; got lo={lo!r}, hi={hi!r}")
    search = np.isfinite(h)
    if axis_window is not None:
        if x_axis is None:
            raise ValueError("axis_window needs x_axis; got x_axis=None")
        search &= np.abs(x - float(x_axis)) <= ck.positive("axis_window", axis_window)
    empty = Flank(np.nan, np.nan, np.nan, np.nan, 0, np.empty(0), np.empty(0))
    if not search.any():
        return PitFlanks(empty, empty, np.nan, np.nan, np.nan, np.nan, np.nan)
    ib = int(np.argmin(np.where(search, h, np.inf)))
    hmin = float(h[ib])
    if h_ref is None:
        refs = [np.nanmax(h[:ib + 1]), np.nanmax(h[ib:])]
    elif np.ndim(h_ref) == 0:
        refs = [float(h_ref)] * 2
    else:
        if len(h_ref) != 2:
            raise ValueError(f"h_ref must be a number or a pair (left, right) in m; got {h_ref!r}")
        refs = [float(v) for v in h_ref]
    dl, dr = refs[0] - hmin, refs[1] - hmin
    left = _flank(x, h, ib, -1, hmin, dl, lo, hi) if dl > 0 else empty
    right = _flank(x, h, ib, +1, hmin, dr, lo, hi) if dr > 0 else empty
    angles = [a for a in (left.angle, right.angle) if np.isfinite(a)]
    mean = float(np.mean(angles)) if angles else np.nan
    return PitFlanks(left, right, mean, float(x[ib]), hmin, float(dl), float(dr))


def pit_outline(x, h, x_left, x_right):
    """Surface points forming the pit outline between its two edges.

    Parameters
    ----------
    x, h : array_like, shape (nb,)
        Surface profile (m), e.g. from :func:`leakdem.measure.surface.surface_profile`.
    x_left, x_right : float
        Pit edges (m), e.g. ``PitMetrics.x_left`` / ``x_right``.

    Returns
    -------
    xo, ho : ndarray
        Bin centres inside ``[x_left, x_right]`` with a finite height, and the
        heights (m); empty when the edges are NaN.
    """
    x = ck.as_1d("x", x)
    h = ck.as_1d("h", h, size=x.size)
    xl, xr = float(x_left), float(x_right)
    if not (np.isfinite(xl) and np.isfinite(xr)):
        return np.empty(0), np.empty(0)
    if xl > xr:
        raise ValueError(f"x_left must be <= x_right; got {x_left!r} > {x_right!r}")
    sel = (x >= xl) & (x <= xr) & np.isfinite(h)
    return x[sel], h[sel]
