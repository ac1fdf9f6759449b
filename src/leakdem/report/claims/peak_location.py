"""Where our peak vertical stress lies: ``peak_location.md``.

Three definitions of "the peak" are located at every sample:

* ``recorded``: the recorded domain peak (series ``peak_szz_x``, ``peak_szz_z``: the
  largest leakage.stress_cell cell of the box, wall and pipe cells excluded): the previous
  horizon rule (horizon.PEAK_RULES ``domain``);
* ``circles, whole box``: the largest valid measurement circle anywhere in the box (the
  same circles as the paper's peak, without its window);
* ``circles above the pipe``: the paper's peak (horizon.PEAK_RULES ``above_pipe``), inside
  its window by construction; its height above the crown is given too.

Each sample's peak is put in one zone, the first that applies: near the surface (within
SURFACE_D pipe diameters of the initial surface), near a side wall (within WALL_D pipe
diameters of it), then by height against the pipe: below the invert, the haunch (beside
the pipe below its springline), the flank (springline to crown), the shoulders (above the
crown within horizon.WINDOW_HALF_WIDTH_D pipe diameters of the defect's vertical), else
the far field. Shares are given over the leakage up to the horizon, and over the horizon's
moving-average window centred at each definition's surge and at the horizon."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...measure.circles import window_peaks
from ..horizon import (DEFAULT_PEAK_RULE, PEAK_RULES, WINDOW_HALF_WIDTH_D, Horizon, above_pipe_peak, circle_maps,
                       horizons_by_rule, peak_window, smooth, smoothing_window)
from ..study import Missing, Run, Study

__all__ = ["ZONES", "zone_of", "peak_tracks", "write_peak_location"]

SURFACE_D = 0.5     # within half a pipe diameter of the initial surface
WALL_D = 1.0        # within a pipe diameter of a side wall
ZONES = ("haunch", "flank", "shoulders", "below invert", "side wall", "surface", "far field")
ZONE_TEXT = {
    "haunch": "beside the pipe, below its springline",
    "flank": "beside the pipe, springline to crown",
    "shoulders": f"above the crown, within {WINDOW_HALF_WIDTH_D:g} D of the defect's vertical",
    "below invert": "below the height of the pipe's invert (beside or under it)",
    "side wall": f"within {WALL_D:g} D of a side wall",
    "surface": f"within {SURFACE_D:g} D of the initial surface",
    "far field": "elsewhere (above the crown farther out, not near a wall)",
}


def zone_of(x, z, g: dict, surface0: float, x_axis: float) -> np.ndarray:
    """The zone (ZONES) of each point ``(x, z)`` (m); "" where not finite."""
    x, z = np.asarray(x, float), np.asarray(z, float)
    D, zp = float(g["pipe_diameter"]), float(g["pipe_z"])
    rp = 0.5 * D
    out = np.full(x.shape, "", dtype=object)
    fin = np.isfinite(x) & np.isfinite(z)
    near_pipe = np.abs(x - float(g["pipe_x"])) <= WINDOW_HALF_WIDTH_D * D
    rules = [("surface", z >= surface0 - SURFACE_D * D),
             ("side wall", np.fmin(x, float(g["width"]) - x) <= WALL_D * D),
             ("below invert", z < zp - rp),
             ("haunch", (z < zp) & near_pipe),
             ("flank", (z < zp + rp) & near_pipe),
             ("shoulders", (z >= zp + rp) & (np.abs(x - x_axis) <= WINDOW_HALF_WIDTH_D * D))]
    left = fin.copy()
    for name, sel in rules:
        hit = left & sel
        out[hit] = name
        left &= ~hit
    out[left] = "far field"
    return out


def peak_tracks(run: Run, g: dict) -> dict:
    """``{definition: (value Pa, x m, z m)}`` per sample for the three definitions."""
    key = ("peak_tracks",)
    if key in run._cache:
        return run._cache[key]
    out = {"recorded": (run.series("peak_szz"), run.series("peak_szz_x"), run.series("peak_szz_z"))}
    w = peak_window(run, g)
    x, z, maps, valid, _ = circle_maps(run, w.radius, g)
    pk = window_peaks(x, z, maps, valid)
    out["circles, whole box"] = (pk.value, pk.x, pk.z)
    ap, _, _ = above_pipe_peak(run, g)
    out["circles above the pipe"] = (ap.value, ap.x, ap.z)
    run._cache[key] = out
    return out


def _around(ts, t0, half):
    return (ts >= t0 - half - 1e-9) & (ts <= t0 + half + 1e-9)


def _shares(zones, sel) -> dict:
    z = zones[sel]
    z = z[z != ""]
    return {k: (float(np.mean(z == k)) if z.size else math.nan) for k in ZONES} | {"n": int(z.size)}


def write_peak_location(study: Study, path, peak_rule: str = DEFAULT_PEAK_RULE):
    """peak_location.md: per case and definition, the share of samples by zone over the
    leakage to the horizon, around the surge and around the horizon, and the horizons each
    peak rule gives."""
    g = study.geometry()
    D = float(g["pipe_diameter"])
    from .tables import _provenance_lines
    parts = ["# Where the peak vertical stress lies", "", *_provenance_lines(study),
             "The paper's shoulder surge (77 kPa, Sec. 3.2.1, Figure 9) is about its domain-wide peak (76 kPa, "
             "Sec. 3.3.2, Figure 17): its domain peak lies at the shoulders above the pipe. Ours is located here in "
             "three definitions (leakdem.report.claims.peak_location):", "",
             "- **recorded**: the recorded domain peak, the largest stress cell (leakage.stress_cell) of the box, "
             "wall and pipe cells excluded (series peak_szz_x, peak_szz_z): the previous horizon rule;",
             "- **circles, whole box**: the largest valid measurement circle anywhere in the box;",
             "- **circles above the pipe**: the paper's peak, the default horizon rule: "
             + PEAK_RULES["above_pipe"] + ".", "",
             "Zones (the first that applies): " + "; ".join(f"*{k}*: {v}" for k, v in ZONE_TEXT.items())
             + f" (D = {D:g} m). Each zone column is the share of samples (%) whose peak lies there; \"on the "
             "window's lowest row\" is the share whose peak is the lowest row of circles of the paper's window (at the "
             "crown's height), where a peak pressed against the pipe sits.", ""]
    try:
        by = horizons_by_rule(study)
    except Missing as exc:
        parts += [f"No horizon: {exc}", ""]
        Path(path).write_text("\n".join(parts))
        return Path(path)
    parts += ["## The horizon each peak rule gives", "", "| peak rule | calibrated horizon (s) | fixed by |", "|---|---|---|"]
    for r, h in by.items():
        parts.append(f"| {r}{' (default)' if r == peak_rule else ''} | "
                     + (f"{h.t:.3g} | {h.rule}" if isinstance(h, Horizon) else f"none | {h}") + " |")
    parts.append("")
    h = by.get(peak_rule)
    t_h = h.t if isinstance(h, Horizon) else math.nan
    if not math.isfinite(t_h):
        alt = [x for x in by.values() if isinstance(x, Horizon)]
        t_h = alt[0].t if alt else math.nan
    runs = list(study.crown_runs())
    try:
        b = study.baseline()
        runs += [r for r in study.replicates(b)[1:]]
    except Missing:
        pass
    notes = sorted({circle_maps(r, peak_window(r, g).radius, g)[4] for r in runs} - {""})
    if notes:
        parts += ["Fallback: " + "; ".join(notes) + ".", ""]
    for label, which in (("over the leakage up to the horizon", "all"), ("around each definition's surge", "surge"),
                         ("around the horizon", "horizon")):
        parts += [f"## {label[0].upper() + label[1:]}"
                  + (f" (t <= {t_h:.3g} s)" if which == "all" and math.isfinite(t_h) else "")
                  + (f" ({t_h:.3g} s, +- half the moving-average window)" if which == "horizon" else ""), "",
                  "| case | seed | peak | samples | " + " | ".join(ZONES)
                  + " | on the window's lowest row | peak (kPa) | z (m) median | above the crown (D) median |",
                  "|" + "---|" * (len(ZONES) + 8)]
        for r in runs:
            tr = peak_tracks(r, g)
            ts = r.series("t")
            half = 0.5 * r.smoothing_window()
            xa = r.axis(g)[0]
            w = peak_window(r, g)
            jammed = r.has("removed/t") and r.opening_jammed()
            cell = float(np.median(np.diff(r.fine_stress()[1])))
            for name, (v, px, pz) in tr.items():
                low = (np.abs(pz - w.z_min) <= 0.5 * cell + 1e-9) & (np.abs(px - w.x_axis) <= w.half_width + 1e-9)
                zones = zone_of(px, pz, g, r.surface0(), xa)
                vs = smooth(ts, v, r.smoothing_window())
                if which == "all":
                    sel = ts <= (t_h if math.isfinite(t_h) else ts[-1]) + 1e-9
                    val = float(np.nanmax(vs[sel])) if sel.any() else math.nan
                elif which == "surge":
                    k = ts <= (t_h if math.isfinite(t_h) else ts[-1]) + 1e-9
                    k0 = int(np.nanargmax(np.where(k, vs, -np.inf))) if np.isfinite(vs[k]).any() else 0
                    sel = _around(ts, ts[k0], half)
                    val = float(vs[k0])
                else:
                    sel = _around(ts, t_h, half) if math.isfinite(t_h) else np.zeros(ts.size, bool)
                    val = float(np.interp(t_h, ts, vs)) if math.isfinite(t_h) else math.nan
                sh = _shares(zones, sel)
                zmed = float(np.nanmedian(pz[sel])) if sel.any() and np.isfinite(pz[sel]).any() else math.nan
                crown = float(g["pipe_z"]) + 0.5 * D
                parts.append(f"| {' = '.join(r.names)}{' (jammed)' if jammed else ''} | {r.seed} | {name} | {sh['n']} | "
                             + " | ".join("" if not math.isfinite(sh[k]) else f"{100 * sh[k]:.0f}" for k in ZONES)
                             + f" | {100 * float(np.mean(low[sel])) if sel.any() else math.nan:.0f}"
                             + f" | {val / 1e3:.1f} | {zmed:.2f} | {(zmed - crown) / D:.2f} |")
        parts.append("")
    parts += [f"The peak column: over the leakage, the largest value of the definition's {smoothing_window(runs[0].series('t')) if runs else 1:g} s "
              "moving average up to the horizon (its surge); around the surge, that surge; around the horizon, its "
              "value there.", ""]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts))
    return path
