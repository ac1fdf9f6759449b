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
from .core import Evaluation, Verdict, geometry, kpa, peak_at, peak_surge
from .uncertainty import Band, single

# The column above the opening is not a shoulder: circles centred within a quarter pipe
# diameter of the defect's vertical (0.25 m, the half-width of the 0.45 m opening at
# particle_scale 3) are left out of both shoulders.
SHOULDER_MIN_OFFSET_D = 0.25
PAPER_C5 = ((77e3, 1.0), (69e3, 0.5))   # kPa and height above the crown (D): z 2.5 -> 2.0 m, crown 1.5 m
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
    half = max(0, int(round(0.5 * smoothing_window(ts) / dt))) if dt > 0 else 0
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


def _circle_value(run: Run, t: float, g: dict, xv: float, zv: float) -> float:
    x, z, m, valid, _, _ = averaged_circles(run, t, g)
    iz, ix = int(np.argmin(np.abs(z - zv))), int(np.argmin(np.abs(x - xv)))
    return float(m[iz, ix]) if valid[iz, ix] else math.nan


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
    rise = (sl > _circle_value(run, 0.0, g, xl, zl)) and (sr > _circle_value(run, 0.0, g, xr, zr))
    ratio = above / (0.5 * (sl + sr)) if math.isfinite(above) else math.nan
    return {"ratio": ratio, "soil": soil, "rise": rise, "sides": bool(xl < w.x_axis < xr), "sh": sh,
            "z": zrow, "z_above": z_above}


def c4(ev: Evaluation):
    b, study = ev.study.baseline(), ev.study
    g, _ = geometry(study)
    if not defects.above_opening_applies(b.defect_angle):
        raise NotApplicable(f"the opening is {b.defect_angle:g} deg from the crown: it faces sideways or down, so "
                            "no soil lies straight above it (the pipe does)")
    parts, oks, noisy, ratio, u_last = [], [], [], math.nan, math.nan
    note = ""
    for frac, lab in ((1 / 3, "1/3"), (2 / 3, "2/3"), (1.0, "horizon")):
        t = frac * ev.t
        rd = _c4_reading(b, t, g)
        ratio = rd["ratio"]
        note = rd["sh"]["note"]
        rng, _ = ev.at(t).range_(lambda r, tt: _c4_reading(r, tt, g)["ratio"])
        u_last = rng if rng is not None else math.nan
        ok = bool(math.isfinite(ratio) and ratio < C4_RATIO and rd["sides"] and rd["soil"] and rd["rise"])
        if rng is not None and math.isfinite(ratio) and abs(ratio - C4_RATIO) <= rng:
            noisy.append(lab)
        oks.append(ok)
        parts.append(f"{lab} (t = {t:.3g} s): above the defect / shoulder mean = {ratio:.2f}"
                     + (f" +- {rng:.2f}" if rng is not None else "")
                     + (f" (shoulders at z = {rd['z']:.2f} m, above the defect at {rd['z_above']:.2f} m)"
                        if math.isfinite(ratio) else " (no valid circle above the defect at or above the shoulders' height)")
                     + ("" if rd["soil"] else ", no soil above the defect at the shoulders' height")
                     + ("" if rd["rise"] else ", a shoulder not above its initial stress")
                     + ("" if rd["sides"] else ", shoulders not on both sides"))
    w = rd["sh"]["window"]
    ours = "; ".join(parts) + (f"; circles of radius {w.radius:.2g} m, shoulders within {w.half_width:.3g} m of the "
                               f"defect's vertical, from the crown to {w.z_max:.3g} m" + (f"; {note}" if note else ""))
    unc = ("+- the flowing replicates' range of the ratio at each reading" if math.isfinite(u_last)
           else "replicate spread unmeasured (fewer than three flowing replicates)")
    return Verdict(ours, all(oks), float(ratio), u_last, C4_RATIO,
                   unmeasurable=(f"the ratio at {', '.join(noisy)} is within the replicates' range of {C4_RATIO:g}"
                                 if noisy else ""), uncertainty=unc)


def _c5_readings(run: Run, t_h: float, g: dict) -> dict:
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
    b, study = ev.study.baseline(), ev.study
    g, _ = geometry(study)
    D = float(g["pipe_diameter"])
    rd = _c5_readings(b, ev.t, g)
    sh = rd["vals"]["horizon"][3]
    w, cell = sh["window"], sh["cell"]
    p0, h0, p1, h1 = rd["p0"], rd["h0"], rd["p1"], rd["h1"]
    if not all(math.isfinite(v) for v in (p0, h0, p1, h1)):
        raise Missing("no valid measurement circle on one side of the defect at a reading time")
    reps = {}
    for key in ("p0", "h0", "p1", "h1"):
        reps[key] = ev.range_(lambda r, t, key=key: _c5_readings(r, t, g)[key])
    rep_note = reps["p0"][1]
    d = ev.disc.get("shoulder_szz")
    quant = 0.5 * cell / D          # a peak's height is known to half a cell
    bands = {}
    for key, val in (("p0", p0), ("p1", p1)):
        rng = reps[key][0]
        bands[key] = Band(val, math.hypot(rng, (d or 0.0) * val) if rng is not None else math.nan, "")
    for key, val in (("h0", h0), ("h1", h1)):
        rng = reps[key][0]
        bands[key] = Band(val, math.hypot(rng / D, quant) if rng is not None else math.nan, "")
    (pp0, ph0), (pp1, ph1) = PAPER_C5
    falls, down = p1 < p0, h1 < h0
    ok = (bands["p0"].contains(pp0) and bands["p1"].contains(pp1) and bands["h0"].contains(ph0)
          and bands["h1"].contains(ph1) and falls and down)
    drop = 1.0 - p1 / p0
    legacy = bool(0.05 <= drop <= 0.20 and h1 < h0 and abs(p0 / pp0 - 1) <= 0.20 and abs(p1 / pp1 - 1) <= 0.20)
    za = w.z_min
    ours = "; ".join(f"{k}: {kpa(v[0])} at z = {v[1]:.2f} m ({v[2]:.2f} D above the crown)"
                     for k, v in rd["vals"].items())
    fmt = lambda bd, s, u, dg: (f"{bd.value * s:.{dg}f} +- {bd.u * s:.{dg}f} {u}" if bd.measured else f"{bd.value * s:.{dg}f} {u}")
    ours += (f"; from {rd['early']} to the horizon {fmt(bands['p0'], 1e-3, 'kPa', 1)} -> {fmt(bands['p1'], 1e-3, 'kPa', 1)} "
             f"({100 * drop:.1f} % down), height {fmt(bands['h0'], 1, 'D', 2)} -> {fmt(bands['h1'], 1, 'D', 2)} above the "
             f"crown (z {za + h0 * D:.2f} -> {za + h1 * D:.2f} m); {'falls' if falls else 'does not fall'} and "
             f"{'moves down' if down else 'does not move down'}; circles of radius {w.radius:.2g} m on "
             f"{cell:.2g} m cells, shoulders {SHOULDER_MIN_OFFSET_D * D:.3g}-{w.half_width:.3g} m from the defect's "
             f"vertical, from the crown to {w.z_max:.3g} m" + (f"; {sh['note']}" if sh["note"] else ""))
    unc = (f"stresses +- the flowing replicates' range ({rep_note}) and {ev.disc.note('shoulder_szz')}; heights +- "
           f"the replicates' range and half a cell ({quant:.2f} D)")
    return Verdict(ours, ok, p1, bands["p1"].u, pp1,
                   unmeasurable="" if bands["p1"].measured else f"the shoulders' replicate spread: {rep_note}",
                   uncertainty=unc, legacy=legacy)


def anchor_horizon(ev: Evaluation):
    """The calibrated horizon's own number: the baseline's peak falls 13.2 % below its surge
    there by construction; its surge level beside the paper's 76 kPa is stated, not counted."""
    b = ev.study.baseline()
    rule = ev.peak_rule
    s, f = peak_surge(b, ev.t, rule), peak_at(b, ev.t, rule)
    if not (math.isfinite(s) and math.isfinite(f)):
        raise Missing("the baseline's peak stress is not finite up to the horizon")
    sp, note = ev.spread(lambda r, t: peak_surge(r, t, rule))
    band = single(s, sp, note, ev.disc, "peak_szz", own=True)
    fall = 1.0 - f / s
    reps = ", ".join(f"{x:.3g}" for x in ev.horizon.replicate_times) if ev.horizon.replicate_times else "-"
    ours = (f"baseline peak ({rule}): surge {kpa(s)}, at the reading time {kpa(f)} ({100 * fall:.1f} % down; "
            f"the calibrated horizon is the median time at which the replicates' peaks have fallen "
            f"{100 * PAPER_FALL:.1f} %, by construction); replicate horizons {reps} s; "
            f"the surge stated beside the paper's {PAPER_SURGE_PA / 1e3:.0f} kPa")
    return Verdict(ours, band.contains(PAPER_SURGE_PA), s, band.u, PAPER_SURGE_PA,
                   uncertainty=band.text(1e-3, "kPa"),
                   unmeasurable="" if band.measured else f"the surge's replicate spread: {note}")
