"""Stages and pit: C2 (three stages, an inverted-cone pit) and C14 (the finished pit's
flank angle against the friction angle)."""
from __future__ import annotations

import math

import numpy as np

from ... import measure as ms
from ..horizon import smooth, smoothing_window
from ..study import Missing, Run, Study
from .core import (LAB_PHI, MIN_REPLICATES, Evaluation, Verdict, flanks, fraction_stats, geometry, judged,
                   settlement_threshold)
from .ensemble import judge_fraction
from .material import model_phi

# C14 reads the pit once it has stopped widening, free of the side walls:
# - steady: from some time to the run's end, and for at least two of the horizon's moving-
#   average windows (2 s at the default 0.1 s output), the 1 s moving average of the mean
#   flank angle stays within PIT_STEADY_DEG and the pit's width within PIT_STEADY_BINS
#   surface bins (the width's resolution: a bin is leakage.surface_bin_diameters mean
#   diameters);
# - free: the pit's edge (its outermost surface bins settled beyond the threshold) stays at
#   least PIT_WALL_CLEARANCE_D pipe diameters from each side wall; closer, the wall shapes
#   the flank (the 8 m box and the crown alone bound a pit reaching both walls at 32 deg).
PIT_STEADY_WINDOWS = 2.0
PIT_STEADY_DEG = 2.0
PIT_STEADY_BINS = 2
PIT_WALL_CLEARANCE_D = 1.0


def _stages(b: Run, t_h: float, study: Study) -> tuple[bool, str, float]:
    """One packing's reading of C2: whether it holds, in words, and the slow stage's share."""
    t, S = b.until("max_settlement", t_h)
    _, m = b.until("removed_mass", t_h)
    thr = settlement_threshold(b)
    if t.size < 8:
        raise Missing(f"fewer than 8 samples before the horizon ({t.size})")
    st = ms.detect_stages(t, S, m, s_threshold=thr, method="breakpoint")
    t0, t1, t2 = st.t_onset, st.t_slow, st.t_collapse
    staged = all(math.isfinite(v) for v in (t0, t1, t2)) and t0 < t1 < t2 < t_h
    s_onset = float(np.interp(t0, t, S)) if math.isfinite(t0) else math.nan
    quiet = math.isfinite(s_onset) and s_onset < thr
    spans = (t1 - t0, t2 - t1, t_h - t2) if staged else (math.nan,) * 3
    slow_longest = staged and spans[1] > max(spans[0], spans[2])
    rate = lambda a, c: (np.interp(c, t, S) - np.interp(a, t, S)) / (c - a)
    faster = staged and rate(t2, t_h) > rate(t1, t2)
    fl = flanks(b, t_h, study)
    g, _ = geometry(study)
    half = 0.5 * b.at("pit_width", t_h) if b.has("series/pit_width") else 0.25 * g["width"]
    cone = (all(math.isfinite(a) and 10.0 <= a <= 60.0 for a in (fl.left.angle, fl.right.angle))
            and abs(fl.x_bottom - b.axis(g)[0]) <= max(half, 1e-9))
    share = spans[1] / (t_h - t0) if staged else math.nan
    ours = (f"onset {t0:.3g} s, slow settlement from {t1:.3g} s, collapse from {t2:.3g} s (stage spans "
            f"{spans[0]:.3g} / {spans[1]:.3g} / {spans[2]:.3g} s; slow = {100 * share:.0f} % of the leakage); "
            f"settlement at onset {s_onset:.3g} m (threshold {thr:.3g} m); settlement rate slow "
            f"{rate(t1, t2) if staged else math.nan:.3g}, collapse {rate(t2, t_h) if staged else math.nan:.3g} m/s; "
            f"flanks {fl.left.angle:.1f} / {fl.right.angle:.1f} deg, bottom at x = {fl.x_bottom:.3g} m")
    return bool(staged and quiet and slow_longest and faster and cone), ours, share


def c2(ev: Evaluation):
    b = ev.study.baseline()
    _, ours, share = _stages(b, ev.t, ev.study)
    k, n, left = ev.per_packing([b], lambda rs: _stages(rs[0], ev.t, ev.study)[0])
    j = judge_fraction(k, n)
    return judged(f"first packing: {ours}; the three stages and the cone on {k} of {n} packings", j,
                  fraction_stats(k, n, left, j), k / n if n else math.nan, math.nan, 0.5)


# ---- C14: the finished pit -------------------------------------------------------------
def pit_history(run: Run, study: Study) -> dict:
    """Per sample: the flank angles (deg; mean, left, right), the pit's width and edges (m)
    of the surface bins settled beyond the threshold. Computed once per run."""
    key = ("pit_history",)
    if key in run._cache:
        return run._cache[key]
    g = study.geometry()
    t = run.series("t")
    thr = settlement_threshold(run)
    x = np.asarray(run.data("surface/x"), float)
    bin_w = float(np.median(np.diff(x))) if x.size > 1 else 0.0
    n = t.size
    out = {k: np.full(n, np.nan) for k in ("angle", "left", "right", "width", "edge_l", "edge_r")}
    for k in range(n):
        xs, h, h0 = run.surface_at(t[k])
        s = np.nan_to_num(h0 - h, nan=0.0)
        inside = np.flatnonzero(s > thr)
        if inside.size < 2:
            continue
        out["edge_l"][k] = x[inside[0]] - 0.5 * bin_w
        out["edge_r"][k] = x[inside[-1]] + 0.5 * bin_w
        out["width"][k] = out["edge_r"][k] - out["edge_l"][k]
        fl = ms.flank_angles(xs, h, h_ref=float(np.nanmean(h0)), x_axis=run.axis(g)[0],
                             axis_window=0.25 * g["width"])
        out["angle"][k], out["left"][k], out["right"][k] = fl.angle_mean, fl.left.angle, fl.right.angle
    window = run.smoothing_window()
    out.update(t=t, bin=bin_w, window=window, angle_s=smooth(t, out["angle"], window),
               wall=np.fmin(out["edge_l"] - 0.0, g["width"] - out["edge_r"]))
    run._cache[key] = out
    return out


def finished_pit(run: Run, study: Study) -> dict:
    """When the pit has stopped widening, free of the side walls (the constants above),
    and its flank angles there: ``{'t': start of the steady stretch (s), 'angle', 'left',
    'right' (deg, means over it)}``; or ``{'reason': why not}``."""
    ph = pit_history(run, study)
    t, a, w, wall = ph["t"], ph["angle_s"], ph["width"], ph["wall"]
    D = float(study.geometry()["pipe_diameter"])
    need = PIT_STEADY_WINDOWS * ph["window"]
    tol_w = PIT_STEADY_BINS * ph["bin"]
    clear = PIT_WALL_CLEARANCE_D * D
    n = t.size
    if n < 2 or not np.isfinite(a).any():
        return {"reason": "no pit with two flanks in the run"}
    # From the end backwards: the longest stretch to the run's end that is steady and free.
    start = None
    for k in range(n - 1, -1, -1):
        seg = slice(k, n)
        ok = (np.isfinite(a[seg]).all() and np.ptp(a[seg]) <= PIT_STEADY_DEG and np.isfinite(w[seg]).all()
              and np.ptp(w[seg]) <= tol_w and np.nanmin(wall[seg]) >= clear)
        if not ok:
            break
        start = k
    if start is not None and t[-1] - t[start] >= need - 1e-9:
        seg = slice(start, n)
        return {"t": float(t[start]), "angle": float(np.nanmean(a[seg])),
                "left": float(np.nanmean(ph["left"][seg])), "right": float(np.nanmean(ph["right"][seg])),
                "span": float(t[-1] - t[start])}
    # Why not: what fails over the run's last stretch of the needed length.
    last = t >= t[-1] - need
    why = []
    if t[-1] - t[0] < need:
        why.append(f"the run ({t[-1] - t[0]:.3g} s) is shorter than the {need:.3g} s a steady pit needs")
    if np.isfinite(w[last]).any() and np.nanmax(w[last]) - np.nanmin(w[last]) > tol_w:
        why.append(f"the pit still widens over the last {need:.3g} s (width {np.nanmin(w[last]):.3g} -> "
                   f"{np.nanmax(w[last]):.3g} m, tolerance {tol_w:.3g} m)")
    if np.isfinite(a[last]).any() and np.nanmax(a[last]) - np.nanmin(a[last]) > PIT_STEADY_DEG:
        why.append(f"its flank angle still moves ({np.nanmin(a[last]):.1f}-{np.nanmax(a[last]):.1f} deg over the last "
                   f"{need:.3g} s, tolerance {PIT_STEADY_DEG:g} deg)")
    if np.isfinite(wall[last]).any() and np.nanmin(wall[last]) < clear:
        why.append(f"its edge comes within {max(np.nanmin(wall[last]), 0.0):.3g} m of a side wall (needs "
                   f"{clear:.3g} m: {PIT_WALL_CLEARANCE_D:g} pipe diameter)")
    if not np.isfinite(a[last]).all():
        why.append("a flank is not measurable over the last stretch")
    return {"reason": "; ".join(why) or "no stretch to the run's end is steady and free of the walls"}


def c14(ev: Evaluation):
    study = ev.study
    b = study.baseline()
    phi, src = model_phi(study)
    ref = phi if math.isfinite(phi) else LAB_PHI
    fin = finished_pit(b, study)
    fl = flanks(b, ev.t, study)
    legacy = bool(math.isfinite(fl.angle_mean) and abs(fl.angle_mean - ref) <= 5.0)
    ref_txt = (f"model friction angle {ref:.1f} deg ({src or 'none measured: the lab 28.9 deg'}); lab "
               f"{LAB_PHI:g} deg")
    if "reason" in fin:
        return Verdict(f"no finished pit: {fin['reason']}; at the reading time the flanks are {fl.left.angle:.1f} / "
                       f"{fl.right.angle:.1f} deg (a pit still forming); {ref_txt}", False, math.nan, math.nan,
                       ref, unmeasurable=f"the pit does not finish free of the walls ({fin['reason']})",
                       uncertainty="-", legacy=legacy)
    flowing, _ = ev.flowing_replicates()
    angles = []
    for r in flowing:
        f = fin if r is b else finished_pit(r, study)
        if "angle" in f:
            angles.append(f["angle"])
    asym = 0.5 * abs(fin["left"] - fin["right"])
    ours = (f"finished pit from t = {fin['t']:.3g} s ({fin['span']:.3g} s to the run's end steady within "
            f"{PIT_STEADY_DEG:g} deg and {PIT_STEADY_BINS} surface bins, edges >= {PIT_WALL_CLEARANCE_D:g} D from "
            f"the walls): mean flank angle {fin['angle']:.1f} deg (left {fin['left']:.1f}, right {fin['right']:.1f}); "
            f"{ref_txt}")
    if len(angles) < MIN_REPLICATES:
        return Verdict(ours, False, fin["angle"], math.nan, ref,
                       unmeasurable=(f"the finished angle's replicate spread is not measured ({len(angles)} of "
                                     f"{MIN_REPLICATES} flowing replicates with a finished pit)"),
                       uncertainty="replicate spread unmeasured", legacy=legacy)
    rng = float(np.ptp(angles))
    u = math.hypot(rng, asym)
    unc = (f"{fin['angle']:.1f} +- {u:.1f} deg (replicates' range {rng:.1f} deg over {len(angles)} finished pits, "
           f"half the left-right difference {asym:.1f} deg; discretisation error unmeasured)")
    return Verdict(ours, abs(fin["angle"] - ref) <= u, fin["angle"], u, ref, uncertainty=unc, legacy=legacy)
