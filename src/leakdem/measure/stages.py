"""Stage detection on time series (claim C2) and the stress-surge lead time.

Series are sampled at increasing times ``t`` (s, or steps: any increasing
clock; the results come back in the same unit). Criteria:

(a) Onset of initial erosion, :func:`onset_time`: the first sample at which
    the removed mass ``m(t)`` exceeds ``threshold`` (default 0 kg/m, i.e. the
    first particle removed). Not interpolated: removal is a discrete event.
    With a removal log, ``min(log_times)`` is the exact answer.
(b) Start of slow settlement, :func:`first_crossing`: the first time the
    maximum surface settlement ``s(t)`` reaches ``threshold`` (m; e.g. one
    mean particle diameter, the smallest settlement a particle surface can
    resolve), interpolated linearly between samples.
(c) Collapse, :func:`collapse_time`, one of
    * ``"rate"`` (default): the settlement rate ``ds/dt`` (central
      differences of ``s``, optionally moving-average smoothed) first exceeds
      ``factor`` times the slow-stage rate for ``min_samples`` consecutive
      samples. The slow-stage rate is the median rate over
      ``[t_slow, t_slow + ref_span)``. Resolution: one sample.
    * ``"breakpoint"``: the break time of the best two-segment least-squares
      line fit of ``s`` over ``[t_slow, t_end]`` (slow line, then collapse
      line). Meant for windows that end before the pit stabilises.
    * ``"fraction"``: the first time ``s`` reaches ``fraction`` of its final
      value ``s[-1]``.

Lead time, :func:`lead_time`: ``t_settle - t_surge`` where ``t_surge`` is the
first time the shoulder (or domain) peak stress rises above its baseline by
the fraction ``rise`` (default 5 %) and ``t_settle`` the first time the
settlement reaches ``s_threshold``. Positive means the stress surge precedes
the first measurable settlement.

Every detector returns NaN when its event does not occur in the series.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = ["Stages", "LeadTime", "SurgeSummary", "first_crossing", "onset_time",
           "settlement_rate", "collapse_time", "detect_stages", "surge_time", "lead_time",
           "surge_summary"]


class Stages(NamedTuple):
    """Stage start times (same unit as ``t``; NaN when not reached).

    Attributes
    ----------
    t_onset : float
        Start of initial erosion (first removal).
    t_slow : float
        Start of slow settlement.
    t_collapse : float
        Start of collapse.
    """

    t_onset: float
    t_slow: float
    t_collapse: float


class LeadTime(NamedTuple):
    """Stress-surge warning time.

    Attributes
    ----------
    t_surge : float
        Time the stress first exceeds ``(1 + rise) * baseline``.
    t_settle : float
        Time the settlement first reaches its threshold.
    lead : float
        ``t_settle - t_surge`` (positive: the stress warns first).
    baseline : float
        Baseline stress used (Pa).
    """

    t_surge: float
    t_settle: float
    lead: float
    baseline: float


class SurgeSummary(NamedTuple):
    """Surge-then-decline summary of a peak-stress history (claims C9, C12).

    Attributes
    ----------
    initial : float
        First value.
    peak : float
        Maximum value.
    t_peak : float
        Time of the maximum.
    final : float
        Mean of the last ``n_final`` values.
    """

    initial: float
    peak: float
    t_peak: float
    final: float


def _series(t, y, name="y"):
    t = ck.as_1d("t", t)
    y = ck.as_1d(name, y, size=t.size)
    if t.size < 2:
        raise ValueError(f"t must hold at least 2 samples; got {t.size}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    return t, y


def first_crossing(t, y, level, *, interpolate=True):
    """First time a series reaches ``level`` from below.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Times (increasing) and values.
    level : float
        Level to reach (``y >= level``).
    interpolate : bool
        Interpolate linearly between the last sample below and the first at
        or above ``level``; otherwise return that first sample time.

    Returns
    -------
    float
        ``t[0]`` if already reached at the first sample; NaN if never.
    """
    t, y = _series(t, y)
    lev = float(level)
    hit = np.nonzero(np.isfinite(y) & (y >= lev))[0]
    if hit.size == 0:
        return np.nan
    k = int(hit[0])
    if k == 0 or not interpolate or not np.isfinite(y[k - 1]):
        return float(t[k])
    return float(t[k - 1] + (lev - y[k - 1]) / (y[k] - y[k - 1]) * (t[k] - t[k - 1]))


def onset_time(t, m, *, threshold=0.0):
    """Onset of initial erosion: first sample with removed mass > ``threshold``.

    Parameters
    ----------
    t : array_like
        Times.
    m : array_like
        Cumulative removed mass (kg/m).
    threshold : float
        Mass that must be exceeded (kg/m), >= 0.

    Returns
    -------
    float
        NaN if no mass is ever removed beyond the threshold.
    """
    t, m = _series(t, m, "m")
    thr = ck.nonneg("threshold", threshold)
    hit = np.nonzero(m > thr)[0]
    return float(t[hit[0]]) if hit.size else np.nan


def _smooth(y, n):
    if n <= 1:
        return y
    k = np.ones(n) / n
    pad = n // 2
    yp = np.concatenate([np.full(pad, y[0]), y, np.full(n - 1 - pad, y[-1])])
    return np.convolve(yp, k, mode="valid")


def settlement_rate(t, s, *, smooth=1):
    """Settlement rate ``ds/dt`` by central differences.

    Parameters
    ----------
    t, s : array_like
        Times and settlement (m).
    smooth : int
        Centred moving-average window (samples) applied to ``s`` first (>= 1).

    Returns
    -------
    ndarray
        Rate (m per unit of ``t``).
    """
    t, s = _series(t, s, "s")
    n = int(smooth)
    if n < 1 or n != smooth:
        raise ValueError(f"smooth must be an integer >= 1; got {smooth!r}")
    return np.gradient(_smooth(s, n), t)


def _two_segment_break(t, s):
    """Index k minimising SSE of separate line fits to [0, k) and [k, n)."""
    n = t.size
    tc = t - t.mean()

    def cums(a):
        return np.concatenate([[0.0], np.cumsum(a)])

    c1, ct, cs, ctt, cts, css = (cums(a) for a in
                                 (np.ones(n), tc, s, tc * tc, tc * s, s * s))

    def sse(a, b):
        nn = c1[b] - c1[a]
        st, ss_, stt, sts, sss = (ct[b] - ct[a], cs[b] - cs[a], ctt[b] - ctt[a],
                                  cts[b] - cts[a], css[b] - css[a])
        vt = stt - st * st / nn
        cov = sts - st * ss_ / nn
        vs = sss - ss_ * ss_ / nn
        return vs - np.where(vt > 0, cov * cov / np.where(vt > 0, vt, 1.0), 0.0)

    ks = np.arange(2, n - 1)
    if ks.size == 0:
        return -1
    tot = np.array([sse(0, k) + sse(k, n) for k in ks])
    return int(ks[np.argmin(tot)])


def collapse_time(t, s, *, t_slow=None, s_threshold=None, method="rate", factor=3.0,
                  ref_span=None, min_samples=3, smooth=1, min_rate=0.0, t_end=None,
                  fraction=0.5):
    """Start of the collapse stage from the settlement history.

    Parameters
    ----------
    t, s : array_like, shape (n,)
        Times and maximum surface settlement (m).
    t_slow : float, optional
        Start of slow settlement; computed from ``s_threshold`` when omitted.
        Needed by ``"rate"`` and ``"breakpoint"``.
    s_threshold : float, optional
        Settlement threshold (m) for :func:`first_crossing` if ``t_slow`` is
        not given.
    method : {"rate", "breakpoint", "fraction"}
        Criterion (module docstring).
    factor : float
        ``"rate"``: rate multiple over the slow-stage rate (> 1).
    ref_span : float, optional
        ``"rate"``: length of the slow-stage reference window (time units);
        default 20 % of ``t[-1] - t_slow``.
    min_samples : int
        ``"rate"``: consecutive samples the criterion must hold (>= 1).
    smooth : int
        ``"rate"``: moving-average window on ``s`` (samples).
    min_rate : float
        ``"rate"``: absolute lower bound of the trigger rate (m per time
        unit), so that a series with no slow-stage motion does not trigger
        on noise.
    t_end : float, optional
        ``"breakpoint"``: end of the fitted window (default ``t[-1]``).
    fraction : float
        ``"fraction"``: fraction of the final settlement, in (0, 1).

    Returns
    -------
    float
        NaN if the criterion is never met.
    """
    t, s = _series(t, s, "s")
    ck.choice("method", method, ("rate", "breakpoint", "fraction"))
    if method == "fraction":
        fr = ck.fraction("fraction", fraction, open_low=True, open_high=True)
        if not np.isfinite(s[-1]) or s[-1] <= 0:
            return np.nan
        return first_crossing(t, s, fr * s[-1])
    if t_slow is None:
        if s_threshold is None:
            raise ValueError(f"method={method!r} needs t_slow or s_threshold; got neither")
        t_slow = first_crossing(t, s, ck.positive("s_threshold", s_threshold))
    t_slow = float(t_slow)
    if not np.isfinite(t_slow):
        return np.nan
    if method == "breakpoint":
        te = t[-1] if t_end is None else float(t_end)
        w = (t >= t_slow) & (t <= te)
        if w.sum() < 5:
            return np.nan
        k = _two_segment_break(t[w], s[w])
        return float(t[w][k]) if k >= 0 else np.nan
    fac = ck.positive("factor", factor)
    if fac <= 1:
        raise ValueError(f"factor must be > 1; got {factor!r}")
    ms = int(min_samples)
    if ms < 1 or ms != min_samples:
        raise ValueError(f"min_samples must be an integer >= 1; got {min_samples!r}")
    rate = settlement_rate(t, s, smooth=smooth)
    span = 0.2 * (t[-1] - t_slow) if ref_span is None else ck.positive("ref_span", ref_span)
    ref = (t >= t_slow) & (t < t_slow + span)
    if not ref.any():
        return np.nan
    trig = max(fac * float(np.median(rate[ref])), ck.nonneg("min_rate", min_rate))
    above = (rate > trig) & (t >= t_slow)
    run = 0
    for k in range(t.size):
        run = run + 1 if above[k] else 0
        if run >= ms:
            return float(t[k - ms + 1])
    return np.nan


def detect_stages(t, s, m, *, s_threshold, mass_threshold=0.0, **collapse_kw):
    """Times of the three stages from settlement and removed-mass histories.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times.
    s : array_like, shape (n,)
        Maximum surface settlement (m).
    m : array_like, shape (n,)
        Cumulative removed mass (kg/m).
    s_threshold : float
        Settlement marking the start of slow settlement (m), > 0.
    mass_threshold : float
        Removed mass marking the onset of erosion (kg/m), >= 0.
    **collapse_kw
        Passed to :func:`collapse_time` (``method``, ``factor``, ...).

    Returns
    -------
    Stages
    """
    t_on = onset_time(t, m, threshold=mass_threshold)
    t_sl = first_crossing(t, s, ck.positive("s_threshold", s_threshold))
    t_co = collapse_time(t, s, t_slow=t_sl, **collapse_kw)
    return Stages(t_on, t_sl, t_co)


def surge_time(t, sigma, *, rise=0.05, baseline=None, n_baseline=1):
    """First time a stress history exceeds its baseline by the fraction ``rise``.

    Parameters
    ----------
    t, sigma : array_like
        Times and stress (Pa), e.g. the shoulder peak ``szz``.
    rise : float
        Relative rise, > 0 (0.05 = 5 %).
    baseline : float, optional
        Baseline stress (Pa); default the mean of the first ``n_baseline``
        samples.
    n_baseline : int
        Samples averaged for the default baseline (>= 1).

    Returns
    -------
    t_surge : float
        Interpolated crossing time; NaN if never.
    baseline : float
        Baseline used (Pa).
    """
    t, sigma = _series(t, sigma, "sigma")
    r = ck.positive("rise", rise)
    if baseline is None:
        nb = int(n_baseline)
        if nb < 1 or nb != n_baseline or nb > t.size:
            raise ValueError(f"n_baseline must be an integer in [1, {t.size}]; got {n_baseline!r}")
        base = float(np.mean(sigma[:nb]))
    else:
        base = float(baseline)
    return first_crossing(t, sigma, base * (1.0 + r)), base


def lead_time(t_sigma, sigma, t_s, s, *, s_threshold, rise=0.05, baseline=None,
              n_baseline=1):
    """Time by which the stress surge precedes the first measurable settlement.

    Parameters
    ----------
    t_sigma, sigma : array_like
        Stress history (times, Pa).
    t_s, s : array_like
        Settlement history (times, m); may be sampled differently.
    s_threshold : float
        First measurable settlement (m), > 0.
    rise, baseline, n_baseline
        As in :func:`surge_time`.

    Returns
    -------
    LeadTime
    """
    ts, base = surge_time(t_sigma, sigma, rise=rise, baseline=baseline, n_baseline=n_baseline)
    tset = first_crossing(t_s, s, ck.positive("s_threshold", s_threshold))
    return LeadTime(ts, tset, tset - ts, base)


def surge_summary(t, y, *, n_final=1):
    """Initial, peak (and its time) and final value of a history.

    Parameters
    ----------
    t, y : array_like
        Times and values (e.g. domain peak ``szz`` in Pa).
    n_final : int
        Number of last samples averaged for ``final`` (>= 1).

    Returns
    -------
    SurgeSummary
    """
    t, y = _series(t, y)
    nf = int(n_final)
    if nf < 1 or nf != n_final or nf > t.size:
        raise ValueError(f"n_final must be an integer in [1, {t.size}]; got {n_final!r}")
    k = int(np.nanargmax(y))
    return SurgeSummary(float(y[0]), float(y[k]), float(t[k]), float(np.mean(y[-nf:])))
