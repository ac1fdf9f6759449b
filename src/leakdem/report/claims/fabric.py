"""Fabric: C6, contacts lost in every direction and most in the horizontal sector, judged
bin by bin against the replicates' spread of each bin."""
from __future__ import annotations

import math

import numpy as np

from ..study import Missing
from .core import Evaluation, Verdict, combine, judge_sign, judged, merge_stats, retention, value_stats
from .ensemble import NOT_REPRODUCED, REPRODUCED, Ensemble, Judgement


def bin_ranges(ev: Evaluation, window: str = "domain"):
    """Per 5-degree bin, the range of R = N/N0 over the baseline's flowing replicates at the
    evaluation time, and a note; ``None`` with too few replicates."""
    flowing, _ = ev.flowing_replicates()
    vals, note = ev.replicate_values(lambda r, t: retention(r, t, window)[3])
    if vals is None:
        return None, note
    R = np.array([retention(r, ev.t, window)[0] for r in flowing], float)
    return np.nanmax(R, axis=0) - np.nanmin(R, axis=0), note


def c6(ev: Evaluation):
    """Every direction loses contacts (no 5-degree bin whose ensemble gains beyond its CI)
    and the horizontal sector most (R_V - R_H > 0 on the ensemble's CI)."""
    b = ev.study.baseline()
    out = []
    for window in ("domain", "figure11"):
        R, rh, rv, _ = retention(b, ev.t, window)
        Rf = R[np.isfinite(R)]
        if Rf.size == 0:
            raise Missing(f"no contacts at the start in the {window} window")
        out.append(f"first packing, {window}: per-bin R in [{Rf.min():.3f}, {Rf.max():.3f}], R_H = {rh:.3f}, "
                   f"R_V = {rv:.3f}")
    bins = [retention(r, ev.t, "domain")[0] if r is not None else None for r in ev.packings(b)]
    bins = np.array([x for x in bins if x is not None], float)
    edges = b.fabric_at(ev.t, "domain")[0]
    centres = 0.5 * (edges[1:] + edges[:-1])
    gains = []
    for k in range(bins.shape[1] if bins.ndim == 2 else 0):
        ci = Ensemble(bins[:, k]).ci()
        if ci.measured and ci.lo > 1.0:
            gains.append(centres[k])
    j_bins = Judgement(NOT_REPRODUCED if gains else REPRODUCED,
                       (f"bins gaining contacts beyond their CI90: {', '.join(f'{c:g}' for c in gains)} deg" if gains
                        else f"no 5-deg bin gains contacts beyond its CI90 over {bins.shape[0]} packings"))
    d = ev.values(lambda r, t: retention(r, t, "domain")[3], b)
    j_d = judge_sign(d, +1, "R_V - R_H")
    j = combine([j_bins, j_d])
    ours = "; ".join(out) + f" (verdict from the whole domain); {j_bins.reason}; {j_d.reason}"
    return judged(ours, j, value_stats(d, Judgement(j_d.verdict, "", interval=d.pi()), 1.0, "", 3, "R_V - R_H"),
                  d.mean, math.nan, 0.0)
