"""Fabric: C6, contacts lost in every direction and most in the horizontal sector, judged
bin by bin against the replicates' spread of each bin."""
from __future__ import annotations

import math

import numpy as np

from ..study import Missing
from .core import Evaluation, Verdict, retention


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
    b = ev.study.baseline()
    out = []
    for window in ("domain", "figure11"):
        R, rh, rv, _ = retention(b, ev.t, window)
        Rf = R[np.isfinite(R)]
        if Rf.size == 0:
            raise Missing(f"no contacts at the start in the {window} window")
        out.append(f"{window}: per-bin R in [{Rf.min():.3f}, {Rf.max():.3f}], R_H = {rh:.3f}, R_V = {rv:.3f}")
    R, rh, rv, dhv = retention(b, ev.t, "domain")
    legacy = bool(np.all(R[np.isfinite(R)] < 1.0) and rh < rv)
    rng, note = bin_ranges(ev, "domain")
    d_rng, _ = ev.range_(lambda r, t: retention(r, t, "domain")[3])
    if rng is None or d_rng is None:
        return Verdict("; ".join(out) + f" (verdict from the whole domain); {note}", False, dhv, math.nan, 0.0,
                       unmeasurable=f"the bins' replicate spread: {note}",
                       uncertainty="per-bin replicate spread unmeasured", legacy=legacy)
    ok_bins = np.isfinite(R) & np.isfinite(rng)
    gain = ok_bins & (R - 1.0 > rng)                 # a gain beyond the bin's own noise
    level = ok_bins & (np.abs(R - 1.0) <= rng)       # no change beyond it
    edges = b.fabric_at(ev.t, "domain")[0]
    centres = 0.5 * (edges[1:] + edges[:-1])
    horiz = dhv > d_rng
    ours = "; ".join(out) + (f" (verdict from the whole domain); {int(np.sum(R[ok_bins] < 1.0))} of "
                             f"{int(ok_bins.sum())} bins below 1, {int(level.sum())} within their replicates' range "
                             f"of 1, {int(gain.sum())} gaining beyond it"
                             + (f" (at {', '.join(f'{c:g}' for c in centres[gain])} deg)" if gain.any() else "")
                             + f"; Delta_HV = R_V - R_H = {dhv:.3f} +- {d_rng:.3f} ({note}); median bin range "
                             f"{float(np.nanmedian(rng)):.3f}")
    unc = (f"per bin +- the flowing replicates' range of its R (median {float(np.nanmedian(rng)):.3f}); Delta_HV +- "
           f"{d_rng:.3f}")
    return Verdict(ours, bool(not gain.any() and horiz), dhv, d_rng, 0.0,
                   unmeasurable="" if abs(dhv) > d_rng else "Delta_HV is within its replicates' range of 0",
                   uncertainty=unc, legacy=legacy)
