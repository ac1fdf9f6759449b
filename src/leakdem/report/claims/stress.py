"""Stress: C3 (the bed before leakage), C4 (low above the defect, high at the shoulders),
C5 (the shoulder peak falls and moves down) and the horizon's own anchor line.

Shoulders are read on measurement circles (horizon.CIRCLE_RADIUS_D pipe diameters, from
the fine stress map) in the window of the paper's peak (horizon.peak_window: from the
crown up to one radius below the surface, within horizon.WINDOW_HALF_WIDTH_D pipe
diameters of the defect's vertical), each side of it, at least SHOULDER_MIN_OFFSET_D pipe
diameters from the vertical: the higher shoulder is then the paper's peak itself, as in
the paper, where its 77 kPa shoulder surge (Sec. 3.2.1) is its 76 kPa domain peak
(Sec. 3.3.2). A map is read on the mean of the circles over the horizon's moving-average
window centred at the reading time (1 s), as the peak's series are."""
from __future__ import annotations

import math

import numpy as np

from ... import defects
from ..horizon import (PAPER_FALL, PAPER_SURGE_PA, circle_maps, peak_window, smoothing_window,
                       window_mask)
from ..study import Missing, NotApplicable, Run
from .core import (Evaluation, Verdict, combine, fraction_stats, geometry, judged, kpa, merge_stats, peak_at,
                   peak_surge, value_stats)
from .ensemble import REPRODUCED, judge_fraction, judge_value

# The column above the opening is not a shoulder: circles centred within a quarter pipe
# diameter of the defect's vertical (0.25 m, the half-width of the 0.45 m opening at
# particle_scale 3) are left out of both shoulders.
SHOULDER_MIN_OFFSET_D = 0.25
# C5: the shoulder peak falls from 77 to 69 kPa and moves from z 2.5 to 2.0 m in the paper's
# 4 m box over its 1 m pipe, i.e. from 1.5 to 2.0 pipe diameters below the surface; placed on
# this run's own geometry (on the default's, the axis 2.5 D deep, that is from 0.5 D above
# the crown onto it; on the crown reading, from 1.0 to 0.5 D above the crown).
PAPER_C5_PA = (77e3, 69e3)
PAPER_C5_DEPTH_D = (1.5, 2.0)   # pipe diameters below the ground surface
# The paper's heights are read off Figure 9d's maps on what looks like a 0.5 m grid: known
# to +-0.25 m (0.25 D), added in quadrature to our prediction interval.
PAPER_C5_RESOLUTION_D = 0.25
# C4's reading of "drops markedly": below half the shoulders' mean.
C4_RATIO = 0.5


def _spearman(a, b):
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    ra -= ra.mean()
    rb -= rb.mean()
    den = math.sqrt(float((ra ** 2).sum() * (rb ** 2).sum()))
    return float((ra * rb).sum() / den) if den > 0 else math.nan


def c3(study):
    d = study.bed_data("stress_field/x", "stress_field/z", "stress_field/szz")
    x, z, szz = d["stress_field/x"], d["stress_field/z"], d["stress_field/szz"]
    g, crown = geometry(study)
    cell = float(np.median(np.diff(x))) if x.size > 1 else 0.0
    cols = (x > cell) & (x < g["width"] - cell)
    rows = (z > crown) & (z < g["height"] - cell)
    if rows.sum() < 3 or cols.sum() < 3:
        raise Missing("the bed's stress map has fewer than 3 rows or columns above the pipe")
    block = szz[np.ix_(rows, cols)]
    mean = np.nanmean(block, axis=1)
    depth = g["height"] - z[rows]
    rho = _spearman(depth, mean)
    cv = np.nanstd(block, axis=1) / np.abs(mean)
    med_cv = float(np.nanmedian(cv))
    return (f"Spearman rho(depth, row-mean sigma_zz) = {rho:.3f} over {rows.sum()} rows; "
            f"median within-row CV = {med_cv:.3f} (holds for any bed settled under gravity)"), \
        rho >= 0.9 and med_cv <= 0.3


# ---- shoulders on circles -------------------------------------------------------------
def averaged_circles(run: Run, t: float, g: dict):
    """``(x, z, map, valid, window, note)``: the circles of the peak's window radius at
    every cell centre, averaged over the moving-average window centred at ``t``."""
    w = peak_window(run, g)
    x, z, maps, valid, note = circle_maps(run, w.radius, g)
    ts = run.series("t")
    dt = float(np.median(np.diff(ts))) if ts.size > 1 else 0.0
    half = max(0, int(round(0.5 * run.smoothing_window() / dt))) if dt > 0 else 0
    k = run.sample_index(t)
    key = ("averaged_circles", k, half)
    if key not in run._cache:
        # invalid circles are NaN at every sample and stay NaN
        run._cache[key] = np.mean(maps[max(0, k - half):k + half + 1], axis=0)
    return x, z, run._cache[key], valid, w, note


def shoulders_at(run: Run, t: float, g: dict) -> dict:
    """The two shoulders at ``t``: ``{'left': (Pa, x, z), 'right': ..., 'max': ..., 'window',
    'note', 'cell'}`` (m); a side without a valid circle reads NaN."""
    x, z, m, valid, w, note = averaged_circles(run, t, g)
    inside = window_mask(x, z, valid, w, SHOULDER_MIN_OFFSET_D * float(g["pipe_diameter"]))
    X = np.meshgrid(x, z)[0]
    out = {"window": w, "note": note, "cell": float(np.median(np.diff(x))) if x.size > 1 else math.nan}
    for side, sel in (("left", X < w.x_axis), ("right", X > w.x_axis)):
        f = np.where(inside & sel & np.isfinite(m), m, -np.inf)
        if not np.isfinite(f).any():
            out[side] = (math.nan, math.nan, math.nan)
            continue
        iz, ix = np.unravel_index(int(np.argmax(f)), f.shape)
        out[side] = (float(m[iz, ix]), float(x[ix]), float(z[iz]))
    out["max"] = max((out["left"], out["right"]), key=lambda p: -math.inf if not math.isfinite(p[0]) else p[0])
    return out


def paper_c5_heights(g: dict) -> tuple[float, float]:
    """The paper's shoulder heights z (m) on geometry ``g``: its depths below the surface."""
    return tuple(float(g["height"]) - d * float(g["pipe_diameter"]) for d in PAPER_C5_DEPTH_D)


def _circle_before(run: Run, g: dict, xv: float, zv: float) -> float:
    """The circle nearest (xv, zv) on sample 0: the bed before any leakage step."""
    w = peak_window(run, g)
    x, z, maps, valid, _ = circle_maps(run, w.radius, g)
    iz, ix = int(np.argmin(np.abs(z - zv))), int(np.argmin(np.abs(x - xv)))
    return float(maps[0][iz, ix]) if valid[iz, ix] else math.nan


def _above(run: Run, t: float, g: dict, xv: float, zv: float) -> tuple[float, float]:
    """``(Pa, z)``: the circle over the defect's vertical at height ``zv``, or the lowest
    valid one above it (a circle at the crown's height over the opening overlaps the pipe)."""
    x, z, m, valid, _, _ = averaged_circles(run, t, g)
    ix = int(np.argmin(np.abs(x - xv)))
    rows = np.flatnonzero(valid[:, ix] & (z >= zv - 0.5 * (z[1] - z[0] if z.size > 1 else 0.0)))
    if not math.isfinite(zv) or rows.size == 0:
        return math.nan, math.nan
    return float(m[rows[0], ix]), float(z[rows[0]])


def _c4_reading(run: Run, t: float, g: dict) -> dict:
    sh = shoulders_at(run, t, g)
    (sl, xl, zl), (sr, xr, zr) = sh["left"], sh["right"]
    w = sh["window"]
    zrow = 0.5 * (zl + zr)
    above, z_above = _above(run, t, g, w.x_axis, zrow)
    sx, shh, _ = run.surface_at(t)
    soil = math.isfinite(z_above) and float(np.interp(w.x_axis, sx, shh)) >= z_above + w.radius
    rise = (sl > _circle_before(run, g, xl, zl)) and (sr > _circle_before(run, g, xr, zr))
    ratio = above / (0.5 * (sl + sr)) if math.isfinite(above) else math.nan
    return {"ratio": ratio, "soil": soil, "rise": rise, "sides": bool(xl < w.x_axis < xr), "sh": sh,
            "z": zrow, "z_above": z_above}


def _c4_holds(rd: dict) -> bool:
    r = rd["ratio"]
    return bool(math.isfinite(r) and r < C4_RATIO and rd["sides"] and rd["soil"] and rd["rise"])


# Figure 9b,c: the stress-redistribution stage, read at 1/3 and 2/3 of the horizon.
C4_TIMES = ((1 / 3, "1/3"), (2 / 3, "2/3"))


def c4(ev: Evaluation):
    b, study = ev.study.baseline(), ev.study
    g, _ = geometry(study)
    if not defects.above_opening_applies(b.defect_angle):
        raise NotApplicable(f"the opening is {b.defect_angle:g} deg from the crown: it faces sideways or down, so "
                            "no soil lies straight above it (the pipe does)")
    times = [(frac * ev.t, lab) for frac, lab in C4_TIMES]
    k, n, left = ev.per_packing([b], lambda rs: all(_c4_holds(_c4_reading(rs[0], t, g)) for t, _ in times))
    j = judge_fraction(k, n)
    parts, note = [], ""
    for t, lab in times:
        ens = ev.values(lambda r, tt: _c4_reading(r, tt, g)["ratio"], b, t)
        rd = _c4_reading(b, t, g)
        note = rd["sh"]["note"]
        ci = ens.ci()
        parts.append(f"{lab} (t = {t:.3g} s): above the defect / shoulder mean = {ens.mean:.2f}"
                     + (f" (CI90 [{ci.lo:.2f}, {ci.hi:.2f}], {ens.note()})" if ci.measured else f" ({ens.note()})")
                     + (f"; first packing: shoulders at z = {rd['z']:.2f} m, above the defect at {rd['z_above']:.2f} m"
                        if math.isfinite(rd["ratio"]) else "; first packing: no valid circle above the defect")
                     + ("" if rd["soil"] else ", no soil above the defect at the shoulders' height")
                     + ("" if rd["rise"] else ", a shoulder not above the bed's stress before leakage")
                     + ("" if rd["sides"] else ", shoulders not on both sides"))
    w = _c4_reading(b, times[-1][0], g)["sh"]["window"]
    ours = ("; ".join(parts) + f"; the pattern holds at both times on {k} of {n} packings; circles of radius "
            f"{w.radius:.2g} m, shoulders within {w.half_width:.3g} m of the defect's vertical, from the crown to "
            f"{w.z_max:.3g} m; 'increases' against sample 0, the bed before leakage" + (f"; {note}" if note else ""))
    return judged(ours, j, fraction_stats(k, n, left, j), k / n if n else math.nan, math.nan, 0.5)


def _c5_readings(run: Run, t_h: float, g: dict) -> dict:
    """The higher shoulder at 1/3, 2/3 of ``t_h`` and at it; read once per run and horizon
    (C5, C5z, their per-packing orderings and the studies all ask for it)."""
    key = ("c5_readings", float(t_h), tuple(sorted(g.items())))
    if key not in run._cache:
        run._cache[key] = _read_c5(run, t_h, g)
    return run._cache[key]


def _read_c5(run: Run, t_h: float, g: dict) -> dict:
    D = float(g["pipe_diameter"])
    vals = {}
    for lab, f in (("1/3", 1 / 3), ("2/3", 2 / 3), ("horizon", 1.0)):
        sh = shoulders_at(run, f * t_h, g)
        p, _, zz = sh["max"]
        vals[lab] = (p, zz, (zz - sh["window"].z_min) / D, sh)
    early = max(("1/3", "2/3"), key=lambda k: vals[k][0] if math.isfinite(vals[k][0]) else -math.inf)
    return {"vals": vals, "early": early, "p0": vals[early][0], "h0": vals[early][2],
            "p1": vals["horizon"][0], "h1": vals["horizon"][2]}


def c5(ev: Evaluation):
    """The shoulder peak's magnitudes: about 77 kPa in Figure 9b,c (the larger of 1/3 and
    2/3 of the horizon), about 69 kPa at the horizon, and falling."""
    b, study = ev.study.baseline(), ev.study
    g, _ = geometry(study)
    disc = ev.disc.get("shoulder_szz")
    parts, stats, lines = [], [], []
    for key, paper, lab in (("p0", PAPER_C5_PA[0], "Figure 9b,c"), ("p1", PAPER_C5_PA[1], "the horizon")):
        ens = ev.values(lambda r, t, key=key: _c5_readings(r, t, g)[key], b)
        j = judge_value(ens, paper, disc)
        parts.append(j)
        stats.append(value_stats(ens, j, 1e-3, "kPa", 1, lab))
        lines.append(f"{lab}: {kpa(ens.mean)} (paper {kpa(paper)})")
    k, n, left = ev.per_packing([b], lambda rs: (lambda rd: rd["p1"] < rd["p0"])(_c5_readings(rs[0], ev.t, g)))
    jf = judge_fraction(k, n)
    parts.append(jf)
    stats.append(fraction_stats(k, n, left, jf, "falling"))
    j = combine(parts)
    rd = _c5_readings(b, ev.t, g)
    w = rd["vals"]["horizon"][3]["window"]
    ours = ("; ".join(lines) + f" (means of the higher shoulder); falls on {k} of {n} packings; first packing: "
            + "; ".join(f"{lab_}: {kpa(v[0])} at z = {v[1]:.2f} m" for lab_, v in rd["vals"].items())
            + f"; circles of radius {w.radius:.2g} m")
    return judged(ours, j, merge_stats(*stats), parts[1].estimate, math.nan, PAPER_C5_PA[1],
                  uncertainty=f"the paper's values against our 90 % prediction intervals ({ev.disc.note('shoulder_szz')})")


def c5_height(ev: Evaluation):
    """The shoulder peak's height: from 1.5 to 2.0 m below the surface (the paper's z 2.5 ->
    2.0 m), each within our prediction interval widened by the paper's reading resolution,
    and moving down."""
    b, study = ev.study.baseline(), ev.study
    g, crown = geometry(study)
    D = float(g["pipe_diameter"])
    z_paper = paper_c5_heights(g)
    parts, stats, lines = [], [], []
    for key, zp, lab in (("h0", z_paper[0], "Figure 9b,c"), ("h1", z_paper[1], "the horizon")):
        ens = ev.values(lambda r, t, key=key: _c5_readings(r, t, g)[key] * D + crown, b)
        j = judge_value(ens, zp, disc_abs=PAPER_C5_RESOLUTION_D * D)
        parts.append(j)
        stats.append(value_stats(ens, j, 1.0, "m", 2, lab))
        lines.append(f"{lab}: z = {ens.mean:.2f} m, {(ens.mean - crown) / D:.2f} D above the crown (paper z = "
                     f"{zp:.2f} m, {(zp - crown) / D:.2f} D)")
    k, n, left = ev.per_packing([b], lambda rs: (lambda rd: rd["h1"] < rd["h0"])(_c5_readings(rs[0], ev.t, g)))
    jf = judge_fraction(k, n)
    parts.append(jf)
    stats.append(fraction_stats(k, n, left, jf, "moving down"))
    j = combine(parts)
    ours = "; ".join(lines) + f" (means); moves down on {k} of {n} packings; crown at z = {crown:.2f} m"
    return judged(ours, j, merge_stats(*stats), parts[1].estimate, math.nan, z_paper[1],
                  uncertainty=f"the paper's heights against our 90 % prediction intervals widened by its reading "
                              f"resolution +-{PAPER_C5_RESOLUTION_D:g} D ({PAPER_C5_RESOLUTION_D * D:.3g} m) in "
                              "quadrature")


def anchor_horizon(ev: Evaluation):
    """The calibrated horizon's own number: the baseline's peak falls 13.2 % below its surge
    there by construction; its surge level beside the paper's 76 kPa is stated, not counted."""
    b = ev.study.baseline()
    rule = ev.peak_rule
    s, f = peak_surge(b, ev.t, rule), peak_at(b, ev.t, rule)
    if not (math.isfinite(s) and math.isfinite(f)):
        raise Missing("the baseline's peak stress is not finite up to the horizon")
    ens = ev.values(lambda r, t: peak_surge(r, t, rule), b)
    j = judge_value(ens, PAPER_SURGE_PA, ev.disc.get("peak_szz"))
    fall = 1.0 - f / s
    reps = ", ".join(f"{x:.3g}" for x in ev.horizon.replicate_times) if ev.horizon.replicate_times else "-"
    ours = (f"baseline peak ({rule}): surge {kpa(ens.mean)} (mean; first packing {kpa(s)}, at the reading time "
            f"{kpa(f)}, {100 * fall:.1f} % down; the calibrated horizon is the median time at which the replicates' "
            f"peaks have fallen {100 * PAPER_FALL:.1f} %, by construction); replicate horizons {reps} s; "
            f"the surge stated beside the paper's {PAPER_SURGE_PA / 1e3:.0f} kPa")
    return judged(ours, j, value_stats(ens, j, 1e-3, "kPa", 1), ens.mean, j.interval.half, PAPER_SURGE_PA)
