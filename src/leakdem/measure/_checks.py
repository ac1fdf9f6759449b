"""Argument checks shared by the measurement modules.

Every failed check raises ``ValueError`` naming the argument, the value that was
given and what is allowed, so a mistyped scene script fails at the call site.
"""

from __future__ import annotations

import numpy as np


def as_1d(name, a, dtype=np.float64, size=None):
    """Return ``a`` as a contiguous 1-D array of ``dtype``; check its length."""
    arr = np.ascontiguousarray(a, dtype=dtype)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array; got shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(
            f"{name} must have length {size} (same as the other per-item arrays); "
            f"got length {arr.shape[0]}"
        )
    return arr


def positive(name, v):
    """Check that a scalar is finite and > 0; return it as float."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number; got {v!r}") from None
    if not np.isfinite(f) or f <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0; got {v!r}")
    return f


def nonneg(name, v):
    """Check that a scalar is finite and >= 0; return it as float."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a non-negative number; got {v!r}") from None
    if not np.isfinite(f) or f < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0; got {v!r}")
    return f


def fraction(name, v, *, open_low=False, open_high=False):
    """Check that a scalar lies in [0, 1] (ends optionally open)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in [0, 1]; got {v!r}") from None
    lo_ok = f > 0.0 if open_low else f >= 0.0
    hi_ok = f < 1.0 if open_high else f <= 1.0
    if not (np.isfinite(f) and lo_ok and hi_ok):
        lo = "(" if open_low else "["
        hi = ")" if open_high else "]"
        raise ValueError(f"{name} must lie in {lo}0, 1{hi}; got {v!r}")
    return f


def rect(name, r):
    """Check a rectangle ``(xmin, xmax, zmin, zmax)`` in m; return a float tuple."""
    try:
        vals = tuple(float(v) for v in r)
    except TypeError:
        raise ValueError(
            f"{name} must be a sequence (xmin, xmax, zmin, zmax) in m; got {r!r}"
        ) from None
    if len(vals) != 4 or not all(np.isfinite(vals)):
        raise ValueError(
            f"{name} must be four finite numbers (xmin, xmax, zmin, zmax) in m; got {r!r}"
        )
    if not (vals[0] < vals[1] and vals[2] < vals[3]):
        raise ValueError(f"{name} must satisfy xmin < xmax and zmin < zmax; got {r!r}")
    return vals


def choice(name, v, allowed):
    """Check that ``v`` is one of ``allowed``."""
    if v not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)}; got {v!r}")
    return v


def bool_mask(name, m, size):
    """Return an optional boolean mask as an array of length ``size`` (None -> all True)."""
    if m is None:
        return np.ones(size, dtype=bool)
    arr = np.asarray(m)
    if arr.dtype != np.bool_:
        raise ValueError(f"{name} must be a boolean array; got dtype {arr.dtype}")
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},); got {arr.shape}")
    return arr


def in_rect(x, z, r):
    """Boolean mask of points inside the half-open rectangle [xmin, xmax) x [zmin, zmax)."""
    return (x >= r[0]) & (x < r[1]) & (z >= r[2]) & (z < r[3])
