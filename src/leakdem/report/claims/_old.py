"""The claims table: C1-C14 of the paper (README, "Claims"), each measured on the artefacts.

Every "ours" value is computed here from the HDF5 artefacts; nothing is typed in. Each
claim states its criterion, the paper's sentence it tests, and where its band comes
from. Verdicts: ``reproduced``, ``not reproduced``, or ``not measurable`` (an input is
missing, or the effect is smaller than the spread of the baseline's replicates; the
reason is given in "ours").

Claims are read at an evaluation **horizon** (:mod:`.horizon`): the *calibrated* one,
fixed by one published number of the baseline alone (its domain peak stress 13.2 %
below its surge, the paper's 76 -> 66 kPa at GWL 4 m), and the *paper-steps* one (the
paper's 3e6 PFC steps under this profile's step-to-seconds mapping). "At the horizon"
values are the state at that time; "surge" values are maxima up to it; stresses are
read on the 1 s moving average the horizon itself uses.

Which cases are compared is read from the artefacts (see :class:`.study.Study`): the
baseline is case 2 of Table 3 (W = 15 cm, GWL = 4 m), the W series the openings at the
baseline water level, the GWL series the water levels at the baseline opening. The
baseline's replicates (independent bed seeds) give the noise floor of the trend claims.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import defects
from .. import measure as ms
from .horizon import SMOOTH_S, Horizon, horizons, smooth, smoothing_window
from .study import Missing, NotApplicable, Run, Study

__all__ = ["Claim", "Verdict", "Evaluation", "evaluate", "evaluate_at", "state_table", "write_csv",
           "write_markdown", "jam_table", "defect_table", "COLUMNS", "VERDICTS", "MIN_REPLICATES"]

COLUMNS = ("horizon", "t_s", "id", "claim", "paper_value", "ours", "criterion", "verdict")
VERDICTS = ("reproduced", "not reproduced", "not measurable", "not applicable")

LAB_PHI = 28.9          # deg, Table 1
# A trend is judged only against the spread of at least this many baseline replicates.
MIN_REPLICATES = 3
# Peak stresses are compared with the paper's within +-20 %: the particle-scale
# sensitivity of cell-averaged peaks measured by the convergence study (15 % between
# particle_scale 3 and 2.5) plus the cell-size choice.
STRESS_BAND = 0.20


@dataclass
class Claim:
    id: str
    claim: str
    paper_value: str
    criterion: str
    ours: str = ""
    verdict: str = "not measurable"
    quote: str = ""
    horizon: str = ""
    t_s: float = math.nan
    value: float = math.nan
    band: tuple = (math.nan, math.nan)

    def row(self) -> dict:
        return {k: getattr(self, k) for k in COLUMNS}


class Verdict(NamedTuple):
    """What a time-dependent claim measured: its text, its pass, and for the horizon
    plot a scalar with its band; ``effect`` / ``spread`` (relative, >= 0) make the verdict
    "not measurable" when the effect does not exceed the replicates' spread."""

    ours: str
    ok: bool
    value: float = math.nan
    band: tuple = (math.nan, math.nan)
    effect: float | None = None
    spread: float | None = None


@dataclass
class Evaluation:
    """A study read at one horizon."""

    study: Study
    horizon: Horizon
    _reps: list = field(default=None, repr=False)
    _split: tuple = field(default=None, repr=False)

    @property
    def t(self) -> float:
        return self.horizon.t

    def replicates(self) -> list[Run]:
        if self._reps is None:
            self._reps = self.study.replicates(self.study.baseline())
        return self._reps

    def flowing_replicates(self) -> tuple[list[Run], list[Run]]:
        """The baseline's replicates whose opening flowed, and those that jammed at once.

        A realisation whose opening jammed is the other outcome of a bimodal scene, not a
        noisy sample of the flowing one: its spread against the flowing ones measures the
        jam, not the noise of erosion. It is reported (with its seed), never dropped silently."""
        if self._split is None:
            jammed = {id(r): r.opening_jammed() for r in self.replicates()}
            self._split = ([r for r in self.replicates() if not jammed[id(r)]],
                           [r for r in self.replicates() if jammed[id(r)]])
        return self._split

    def spread(self, quantity) -> tuple[float | None, str]:
        """Range over |mean| of ``quantity(run, t)`` across the baseline's replicates whose
        opening flowed, and a note; ``None`` with fewer than MIN_REPLICATES of them."""
        flowing, jammed = self.flowing_replicates()
        jam_note = (f"; {len(jammed)} of {len(flowing) + len(jammed)} replicates jammed at once "
                    f"(seed {', '.join(str(r.seed) for r in jammed)}), not in the spread" if jammed else "")
        if len(flowing) < MIN_REPLICATES:
            return None, (f"replicate spread not measured ({len(flowing)} flowing of {MIN_REPLICATES} "
                          f"baseline replicates needed{jam_note})")
        v = np.array([quantity(r, self.t) for r in flowing], float)
        v = v[np.isfinite(v)]
        if v.size < MIN_REPLICATES or not np.mean(v):
            return None, "replicate spread not measurable (non-finite values)" + jam_note
        sp = float((v.max() - v.min()) / abs(v.mean()))
        return sp, f"baseline replicate spread {100 * sp:.1f} % (n = {v.size} flowing{jam_note})"


def _pct(x):
    return f"{100 * x:+.1f} %"


def _kpa(x):
    return f"{x / 1e3:.1f} kPa"


def _monotone(vals, decreasing=True):
    d = np.diff(np.asarray(vals, float))
    return bool(np.all(d < 0) if decreasing else np.all(d > 0))


def _geometry(study):
    g = study.geometry()
    return g, g["pipe_z"] + 0.5 * g["pipe_diameter"]


def _mean_diameter(run: Run) -> float:
    pc = run.config().get("scene", run.config()).get("particles", {}) if run.config() else {}
    scale = pc.get("particle_scale", run.attrs.get("particle_scale", 1.0))
    return (pc.get("r_min", 0.006) + pc.get("r_max", 0.009)) * scale


def _leakage(run: Run) -> dict:
    c = run.config()
    return c.get("leakage", {}) if c else {}


def _settlement_threshold(run: Run) -> float:
    return float(_leakage(run).get("settlement_threshold_diameters", 1.0)) * _mean_diameter(run)


# ---- quantities at a time t (also used for the replicate spreads) --------------------
def settlement(run: Run, t: float) -> float:
    return run.at("max_settlement", t)


def _smoothed_series(run: Run, name: str):
    """A series on the moving average the horizon uses (window from the whole run);
    computed once per run and series (claims, spreads and the horizon plot reread it)."""
    key = ("smoothed", name)
    if key not in run._cache:
        ts = run.series("t")
        run._cache[key] = (ts, smooth(ts, run.series(name), smoothing_window(ts)))
    return run._cache[key]


def smoothed(run: Run, name: str, t: float) -> float:
    ts, ys = _smoothed_series(run, name)
    return float(np.interp(t, ts, ys))


def surge(run: Run, name: str, t: float) -> float:
    ts, ys = _smoothed_series(run, name)
    k = run.sample_index(t) + 1
    return float(np.nanmax(ys[:k])) if k else math.nan


def retention(run: Run, t: float, window: str = "domain"):
    """``(R per bin, R_H, R_V, Delta_HV)`` at ``t`` in a fabric window, the paper's way:
    N / N0 per 5-degree bin, sector means over +-15 deg about 0/180 and 90/270 deg."""
    edges, c0, c = run.fabric_at(t, window)
    R = ms.retention(c, c0)
    rh, rv, dhv = ms.sector_means(R, edges)
    return R, float(rh), float(rv), float(dhv)


def flanks(run: Run, t: float, study: Study):
    g = study.geometry()
    x, h, h0 = run.surface_at(t)
    # the pit's bottom is sought about the vertical through the run's defect (the crown's
    # for the paper's cases)
    return ms.flank_angles(x, h, h_ref=float(np.nanmean(h0)), x_axis=run.axis(g)[0], axis_window=0.25 * g["width"])


def _not_measurable_note(effect, spread):
    return spread is not None and effect is not None and abs(effect) <= spread


# ---- the claims ----------------------------------------------------------------------
def _layer_calibrations(study) -> str:
    """The ground layers calibrated on their own (the baseline case's contact record):
    listed beside C1, which judges the contact section's material, as the paper has one."""
    try:
        record = json.loads(study.baseline().attrs.get("contact_json", "{}"))
    except (Missing, json.JSONDecodeError):
        return ""
    out = []
    for layer in record.get("layers") or ():
        cal = layer.get("calibration")
        if cal:
            out.append(f"layer {layer.get('name', '?')} calibrated on its own grains: phi = {cal['phi_deg']:.2f} deg "
                       f"with mu = {layer['friction']:.4g}, mu_r = {layer['rolling_friction']:.4g} "
                       f"({cal['n_trials']} trials, {'converged' if cal['converged'] else 'NOT converged'} on "
                       f"{cal['target_deg']:g} +- {cal['tol_deg']:g} deg; not judged against the paper)")
    return ("; " + "; ".join(out)) if out else ""


def c1(study):
    paper_phi = 30.65  # deg, the paper's simulated direct-shear angle (Sec. 2.3)
    s = study.shear_summary()  # the shear tests shear the contact section as written: Table 2
    if "friction_angle_deg" not in s:
        raise Missing("shear summary has no friction_angle_deg")
    phi_t2 = float(s["friction_angle_deg"])
    source = (study.config.get("contact") or {}).get("source")
    try:
        cal = study.calibration_summary()
    except Missing:
        if source == "calibrated":  # the profile's bed and cases ran on a calibration not given here
            raise
        cal = None
    if cal is not None:
        phi, tol = float(cal["phi_deg"]), float(cal["tol_deg"])
        mp = cal["chosen"]
        material = (f"calibrated phi = {phi:.2f} deg (c = {cal['c_pa'] / 1e3:.2f} kPa, R^2 = {cal['r2']:.3f}) "
                    f"with mu = {mp['friction']:.4g}, mu_r = {mp['rolling_friction']:.4g}, "
                    f"kn/ks = {mp['stiffness_ratio']:.4g} (knobs {', '.join(cal['knobs'])}; "
                    f"{cal['n_trials']} trials, {'converged' if cal['converged'] else 'NOT converged'} on "
                    f"{cal['target_deg']:g} +- {tol:g} deg)")
    else:  # contact.source table2: the material downstream is Table 2's own
        phi = phi_t2
        tol = float((study.config.get("calibration") or {}).get("tol_deg", 1.0))
        material = (f"no calibration (contact.source: {source or 'table2'}): the material is Table 2's, "
                    f"phi = {phi:.2f} deg")
    ok = abs(phi - paper_phi) <= tol and abs(phi - LAB_PHI) <= 2.0
    material += _layer_calibrations(study)
    return (f"{material}; Table 2's own angle {phi_t2:.2f} deg (c = {float(s.get('cohesion_pa', math.nan)) / 1e3:.2f}"
            f" kPa); |phi - 30.65| = {abs(phi - paper_phi):.2f} deg (tolerance {tol:g}), |phi - 28.9| = "
            f"{abs(phi - LAB_PHI):.2f} deg (paper's acceptance 2)"), ok


def c2(ev: Evaluation):
    b, t_h = ev.study.baseline(), ev.t
    t, S = b.until("max_settlement", t_h)
    _, m = b.until("removed_mass", t_h)
    thr = _settlement_threshold(b)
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
    fl = flanks(b, t_h, ev.study)
    g, _ = _geometry(ev.study)
    half = 0.5 * b.at("pit_width", t_h) if b.has("series/pit_width") else 0.25 * g["width"]
    cone = (all(math.isfinite(a) and 10.0 <= a <= 60.0 for a in (fl.left.angle, fl.right.angle))
            and abs(fl.x_bottom - b.axis(g)[0]) <= max(half, 1e-9))
    share = spans[1] / (t_h - t0) if staged else math.nan
    ours = (f"onset {t0:.3g} s, slow settlement from {t1:.3g} s, collapse from {t2:.3g} s (stage spans "
            f"{spans[0]:.3g} / {spans[1]:.3g} / {spans[2]:.3g} s; slow = {100 * share:.0f} % of the leakage); "
            f"settlement at onset {s_onset:.3g} m (threshold {thr:.3g} m); settlement rate slow "
            f"{rate(t1, t2) if staged else math.nan:.3g}, collapse {rate(t2, t_h) if staged else math.nan:.3g} m/s; "
            f"flanks {fl.left.angle:.1f} / {fl.right.angle:.1f} deg, bottom at x = {fl.x_bottom:.3g} m")
    return Verdict(ours, bool(staged and quiet and slow_longest and faster and cone), share, (0.34, 1.0))


def c3(study):
    d = study.bed_data("stress_field/x", "stress_field/z", "stress_field/szz")
    x, z, szz = d["stress_field/x"], d["stress_field/z"], d["stress_field/szz"]
    g, crown = _geometry(study)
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
            f"median within-row CV = {med_cv:.3f}"), rho >= 0.9 and med_cv <= 0.3


def _spearman(a, b):
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    ra -= ra.mean()
    rb -= rb.mean()
    den = math.sqrt(float((ra ** 2).sum() * (rb ** 2).sum()))
    return float((ra * rb).sum() / den) if den > 0 else math.nan


def _cell(x, z, xv, zv):
    return int(np.argmin(np.abs(z - zv))), int(np.argmin(np.abs(x - xv)))


def c4(ev: Evaluation):
    b, study = ev.study.baseline(), ev.study
    g, crown = _geometry(study)
    if not defects.above_opening_applies(b.defect_angle):
        raise NotApplicable(f"the opening is {b.defect_angle:g} deg from the crown: it faces sideways or down, so "
                            "no soil lies straight above it (the pipe does)")
    xa, _ = b.axis(g)  # the vertical through the opening's mouth (the crown's: pipe_x)
    x, z, szz0 = b.stress_at(0.0)
    cell = float(np.median(np.diff(x))) if x.size > 1 else 0.0
    parts, oks = [], []
    for frac, lab in ((1 / 3, "1/3"), (2 / 3, "2/3"), (1.0, "horizon")):
        t = frac * ev.t
        _, _, szz = b.stress_at(t)
        zl, zr = b.at("shoulder_left_z", t), b.at("shoulder_right_z", t)
        xl, xr = b.at("shoulder_left_x", t), b.at("shoulder_right_x", t)
        sl, sr = b.at("shoulder_left_szz", t), b.at("shoulder_right_szz", t)
        zrow = 0.5 * (zl + zr)
        row = int(np.argmin(np.abs(z - zrow)))
        cols = np.abs(x - xa) <= max(0.5 * b.W_model, 0.5 * cell)
        above = float(np.nanmean(szz[row, cols]))
        sx, sh, _ = b.surface_at(t)
        soil = float(np.interp(xa, sx, sh)) >= z[row] + 0.5 * cell
        rise = sl > szz0[_cell(x, z, xl, zl)] and sr > szz0[_cell(x, z, xr, zr)]
        sides = xl < xa < xr
        ratio = above / (0.5 * (sl + sr))
        oks.append(bool(ratio < 0.5 and sides and soil and rise))
        parts.append(f"{lab} (t = {t:.3g} s): above the defect / shoulder mean = {ratio:.2f}"
                     + ("" if soil else ", no soil above the defect at the shoulders' height")
                     + ("" if rise else ", a shoulder not above its initial stress")
                     + ("" if sides else ", shoulders not on both sides"))
    return Verdict("; ".join(parts), all(oks), float(ratio), (0.0, 0.5))


def _shoulder_map(run: Run, study: Study, t: float, lateral: float):
    """The higher shoulder of the stress map at ``t`` within ``lateral`` m of the axis."""
    g, crown = _geometry(study)
    x, z, szz = run.stress_at(t)
    cell = float(np.median(np.diff(x)))
    grid = ms.make_grid((0.0, g["width"], 0.0, g["height"]), cell)
    if grid.x.size != x.size or grid.z.size != z.size:
        raise Missing("the stored stress map does not match the box")
    excl = ms.wall_cell_mask(grid, box=(0.0, g["width"], 0.0), circles=[(g["pipe_x"], g["pipe_z"], 0.5 * g["pipe_diameter"])])
    xa, za = run.axis(g)  # the crown for the paper's cases
    sh = ms.shoulder_peaks(x, z, szz, x_axis=xa, z_band=(za, g["height"] - 2 * cell),
                           min_offset=0.25 * g["pipe_diameter"], max_offset=lateral, exclude=excl)
    return float(sh.max.value), float(sh.max.z), cell


def c5(ev: Evaluation):
    b, study = ev.study.baseline(), ev.study
    g, _ = _geometry(study)
    lateral = 1.5 * g["pipe_diameter"]
    vals = {lab: _shoulder_map(b, study, f * ev.t, lateral) for lab, f in (("1/3", 1 / 3), ("2/3", 2 / 3), ("horizon", 1.0))}
    early = max(("1/3", "2/3"), key=lambda k: vals[k][0])
    p0, z0, cell = vals[early]
    p1, z1, _ = vals["horizon"]
    drop = 1.0 - p1 / p0
    ok = (0.05 <= drop <= 0.20 and z1 < z0 and abs(p0 / 77e3 - 1) <= STRESS_BAND and abs(p1 / 69e3 - 1) <= STRESS_BAND)
    ours = "; ".join(f"{k}: {_kpa(v[0])} at z = {v[1]:.2f} m" for k, v in vals.items())
    ours += f"; from {early} to the horizon {100 * drop:.1f} % down (cells {cell:.2g} m, within {lateral:.2g} m of the axis)"
    return Verdict(ours, ok, drop, (0.05, 0.20))


def c6(ev: Evaluation):
    b = ev.study.baseline()
    out, ok = [], None
    for window in ("domain", "figure11"):
        R, rh, rv, _ = retention(b, ev.t, window)
        Rf = R[np.isfinite(R)]
        if Rf.size == 0:
            raise Missing(f"no contacts at the start in the {window} window")
        this = bool(np.all(Rf < 1.0)) and rh < rv
        ok = this if ok is None else ok
        out.append(f"{window}: per-bin R in [{Rf.min():.3f}, {Rf.max():.3f}], R_H = {rh:.3f}, R_V = {rv:.3f}")
    _, rh, rv, _ = retention(b, ev.t, "domain")
    return Verdict("; ".join(out) + " (verdict from the whole domain)", ok, rv - rh, (0.0, math.inf))


def _two_W(study):
    runs = study.w_series()
    if len(runs) < 2:
        raise Missing(f"needs at least two openings at the baseline water level; found {len(runs)}")
    return runs


def c7(ev: Evaluation):
    runs = _two_W(ev.study)
    lo, hi = runs[0], runs[-1]
    s_lo, s_hi = settlement(lo, ev.t), settlement(hi, ev.t)
    if not s_lo > 0:
        raise Missing(f"{lo.label}: no settlement at the horizon (max_settlement = {s_lo:.3g} m)")
    r = s_hi / s_lo - 1
    sp, note = ev.spread(settlement)
    return Verdict(f"S(W={100 * hi.W:.0f} cm) = {s_hi:.3g} m, S(W={100 * lo.W:.0f} cm) = {s_lo:.3g} m: "
                   f"{_pct(r)}; {note}", 0.16 <= r <= 0.48, r, (0.16, 0.48), r, sp)


def _level_time(t, y, level):
    k = np.nonzero(y >= level)[0]
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def c8(ev: Evaluation):
    runs = _two_W(ev.study)
    level = 0.5 * min(float(np.nanmax(r.until("peak_disp", ev.t)[1])) for r in runs)
    if not level > 0:
        raise Missing("peak vertical displacement never rises above zero before the horizon")
    times, rates = [], []
    for r in runs:
        t, y = r.until("peak_disp", ev.t)
        times.append(_level_time(t, y, level))
        if t.size < 2:
            raise Missing("fewer than two samples of the peak displacement before the horizon")
        k = max(1, int(round(smoothing_window(r.series("t")) / max(float(np.median(np.diff(t))), 1e-12))))
        k = min(k, t.size)  # a window no longer than the series (np.convolve 'same' would grow it)
        ys = np.convolve(y, np.ones(k) / k, mode="same")
        rates.append(float(np.nanmax(np.gradient(ys, t))))
    ok = _monotone(times, True) and _monotone(rates, False)
    effect = (times[0] - times[-1]) / times[0] if times[0] else None
    sp, note = ev.spread(lambda r, t: _level_time(*r.until("peak_disp", t), level))
    ours = "; ".join(f"W={100 * r.W:.0f} cm: t({level:.3g} m) = {ti:.3g} s, max rate {ra:.3g} m/s"
                     for r, ti, ra in zip(runs, times, rates))
    return Verdict(ours + f"; {note}", ok, effect if effect is not None else math.nan, (0.0, math.inf), effect, sp)


def c9(ev: Evaluation):
    runs = _two_W(ev.study)
    surges = np.array([surge(r, "peak_szz", ev.t) for r in runs])
    finals = [smoothed(r, "peak_szz", ev.t) for r in runs]
    spread = float((surges.max() - surges.min()) / surges.mean())
    ok = spread <= 0.10 and _monotone(finals, True)
    effect = (finals[0] - finals[-1]) / finals[0]
    sp, note = ev.spread(lambda r, t: smoothed(r, "peak_szz", t))
    ours = "; ".join(f"W={100 * r.W:.0f} cm: surge {_kpa(s)}, at the horizon {_kpa(f)}"
                     for r, s, f in zip(runs, surges, finals))
    return Verdict(ours + f"; surge spread {100 * spread:.1f} %; {note}", ok, spread, (0.0, 0.10), effect, sp)


def c10(ev: Evaluation):
    runs = _two_W(ev.study)
    if len(runs) < 3:
        raise Missing(f"a peak of Delta_HV needs at least three openings; found {len(runs)}")
    fab = [retention(r, ev.t) for r in runs]
    RH, RV, D = [f[1] for f in fab], [f[2] for f in fab], [f[3] for f in fab]
    ws = [r.W for r in runs]
    k = int(np.argmax(D))
    target = int(np.argmin([abs(w - 0.15) for w in ws]))
    interior = 0 < target < len(ws) - 1
    ok = _monotone(RH) and _monotone(RV) and k == target and interior
    others = [d for i, d in enumerate(D) if i != target]
    effect = (D[target] - max(others)) / abs(D[target]) if D[target] else None
    sp, note = ev.spread(lambda r, t: retention(r, t)[3])
    ours = "; ".join(f"W={100 * w:.0f} cm: R_H {a:.3f}, R_V {b:.3f}, Delta_HV {c:.3f}"
                     for w, a, b, c in zip(ws, RH, RV, D))
    return Verdict(ours + f"; Delta_HV peaks at {100 * ws[k]:.0f} cm; {note} (of Delta_HV)", ok,
                   effect if effect is not None else math.nan, (0.0, math.inf), effect, sp)


def _gwl_triplet(study):
    runs = study.gwl_series()
    dry = [r for r in runs if not r.water]
    wet = [r for r in runs if r.water]
    if not dry:
        raise Missing("needs a case without water (gwl = 0) at the baseline opening")
    if len(wet) < 2:
        raise Missing(f"needs two water levels above 0 at the baseline opening; found {len(wet)}")
    return dry[0], wet[0], wet[-1]


def c11(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    S0, S3, S4 = (settlement(r, ev.t) for r in (dry, mid, top))
    if not (S0 > 0 and S3 > 0):
        raise Missing("a lower water level has no settlement at the horizon")
    a, b = S4 / S0 - 1, S4 / S3 - 1
    ok = 0.271 <= a <= 0.813 and 0.084 <= b <= 0.252
    sp, note = ev.spread(settlement)
    return Verdict(f"S(GWL {top.gwl:g} m) = {S4:.3g} m vs GWL {dry.gwl:g} m: {_pct(a)}, vs GWL {mid.gwl:g} m: "
                   f"{_pct(b)}; {note} (judged on the smaller effect)", ok, a, (0.271, 0.813), min(a, b, key=abs), sp)


PAPER_C12 = ((76e3, 66e3), (67e3, 60e3), (64e3, 60e3))  # GWL 4, 3, 0


def c12(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    vals = [(surge(r, "peak_szz", ev.t), smoothed(r, "peak_szz", ev.t)) for r in (top, mid, dry)]
    decline = all(f < s for s, f in vals)
    surges = [s for s, _ in vals]
    drops = [s - f for s, f in vals]
    order = surges[0] > surges[1] > surges[2] and drops[0] > drops[1] > drops[2]
    within = all(abs(s / ps - 1) <= STRESS_BAND and abs(f / pf - 1) <= STRESS_BAND
                 for (s, f), (ps, pf) in zip(vals, PAPER_C12))
    effect = (drops[1] - drops[2]) / drops[1] if drops[1] else None
    sp, note = ev.spread(lambda r, t: surge(r, "peak_szz", t) - smoothed(r, "peak_szz", t))
    ours = "; ".join(f"GWL {r.gwl:g} m: {_kpa(s)} -> {_kpa(f)}" for r, (s, f) in zip((top, mid, dry), vals))
    if ev.horizon.name == "calibrated":
        ours += "; the GWL 4 m fall is fixed by the calibrated horizon (not a prediction)"
    return Verdict(ours + f"; {note} (of the fall)", decline and order and within,
                   1.0 - vals[1][1] / vals[1][0], (0.0, math.inf), effect, sp)


def c13(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    runs = ev.study.gwl_series()
    f0, f4 = retention(dry, ev.t), retention(top, ev.t)
    rv = f4[2] / f0[2] - 1
    rh = f4[1] / f0[1] - 1
    d0 = f0[3]
    if d0 == 0:
        raise Missing("Delta_HV is 0 without water, so its relative change is undefined")
    dd = f4[3] / d0 - 1
    rising = _monotone([retention(r, ev.t)[3] for r in runs], False)
    ok = (-0.096 <= rv <= -0.032 and -0.165 <= rh <= -0.055 and 0.191 <= dd <= 0.573 and rising)
    sp, note = ev.spread(lambda r, t: retention(r, t)[1])
    return Verdict(f"GWL {top.gwl:g} vs {dry.gwl:g} m (whole domain): R_V {_pct(rv)}, R_H {_pct(rh)}, Delta_HV "
                   f"{_pct(dd)}; Delta_HV {'rises' if rising else 'does not rise'} monotonically with GWL; "
                   f"{note} (of R_H)", ok, rh, (-0.165, -0.055), rh, sp)


def _model_phi(study):
    """The model's own friction angle: the calibrated material's, else the shear fit's."""
    try:
        cal = study.calibration_summary()
        return float(cal["phi_deg"]), "calibrated material"
    except (AttributeError, Missing, KeyError, TypeError):
        pass
    try:
        return float(study.shear_summary()["friction_angle_deg"]), "direct shear"
    except (Missing, KeyError):
        return math.nan, ""


def c14(ev: Evaluation):
    fl = flanks(ev.study.baseline(), ev.t, ev.study)
    ang = float(fl.angle_mean)
    if not math.isfinite(ang):
        raise Missing("the pit at the horizon has no measurable flank angle")
    phi, src = _model_phi(ev.study)
    ref = phi if math.isfinite(phi) else LAB_PHI
    ours = (f"mean flank angle {ang:.1f} deg (left {fl.left.angle:.1f}, right {fl.right.angle:.1f}); model friction "
            f"angle {ref:.1f} deg ({src or 'none measured: the lab 28.9 deg'}); lab 28.9 deg")
    return Verdict(ours, abs(ang - ref) <= 5.0, ang - ref, (-5.0, 5.0))


Q = {
    "C2": "Once its upper boundary extends to the ground surface, the surface soil begins to move downward slowly, "
          "and the system enters a slow-settlement stage ... This stage occupies the longest portion of the "
          "evolution. (Sec. 3.1; the final pit: 'an inverted-cone profile')",
    "C3": "in the initial stage before leakage (Figure 9a), the vertical stress increases with depth and is "
          "essentially uniform at a given elevation above the pipe. (Sec. 3.2)",
    "C4": "a concave, symmetric, vertical stress pattern develops above the pipe: the stress directly above the "
          "defect drops markedly, whereas it increases on both sides (Sec. 3.2, Figure 9b,c)",
    "C5": "in the later stage of erosion (Figure 9d) ... the peak side surge decreases from about 77 to 69 kPa and "
          "its vertical position shifts downward (toward smaller z), from z 2.5 m to z 2.0 m. (Sec. 3.2)",
    "C6": "contact counts decrease in all directions due to particle loss and loosening of the skeleton; however, "
          "the horizontal sector exhibits the largest reduction (Sec. 3.3.1)",
    "C7": "The ground-surface settlement profiles extracted at 3 x 10^6 steps (Figure 13) show that the maximum "
          "settlement grows with defect size; for example, the 17 cm case is about 32% higher than the 13 cm case. (Sec. 3.3.2)",
    "C8": "As the defect size increases, the peak occurs earlier in time and the vertical displacement rate "
          "increases. (Sec. 3.3.2, Figure 12)",
    "C9": "the domain-wide peak vertical stress attained during the surge varies little among defect sizes ... the "
          "final peak vertical stress decreases as defect size increases. (Sec. 3.3.2, Figure 14)",
    "C10": "both R_H and R_V decrease monotonically with increasing defect width; Delta_HV peaks at 15 cm and "
           "slightly declines at 17 cm. (Sec. 3.3.2, Figure 15)",
    "C11": "at 3 x 10^6 steps the maximum surface settlement at GWL = 4 m exceeds those at 0 m and 3 m by 54.2% and "
           "16.8%, respectively. (Sec. 3.4, Figure 16)",
    "C12": "The surge and subsequent drop are most pronounced at GWL = 4 m, with the peak decreasing from 76 kPa to "
           "66 kPa; they are intermediate at GWL = 3 m (from 67 kPa to 60 kPa) and smallest at GWL = 0 m (from 64 "
           "kPa to 60 kPa). (Sec. 3.4, Figure 17)",
    "C13": "Relative to GWL = 0 m, at GWL = 4 m R_V and R_H decrease by approximately 6.4% and 11.0%, respectively, "
           "while Delta_HV increases by about 38.2%. (Sec. 3.4, Figure 18)",
    "C14": "pit side-wall angle close to the internal friction angle of the sand (Sec. 3.1 and Conclusions)",
}

CLAIMS = [
    (c1, Claim("C1", "simulated direct-shear friction angle", "30.65 deg (lab 28.9 deg)",
               "the paper: \"Micro-parameters—particle friction coefficient, normal–tangential stiffness "
               "ratio, and rolling resistance coefficient—were iteratively tuned (trial-and-error) until the "
               "simulated macroscopic response matched that of the tested sand. [...] fitting the "
               "Mohr–Coulomb strength envelope gives a simulated friction angle of 30.65°, within ±2° "
               "of the measured 28.9°.\" Ours: the Mohr-Coulomb peak angle of the calibrated micro-parameters "
               "(calibration.h5; Table 2's own when contact.source is table2) within the calibration tolerance "
               "(calibration.tol_deg, default 1 deg) of 30.65 deg, and |phi - 28.9 deg| <= 2 deg (the paper's own "
               "acceptance); Table 2's own angle (shear.h5) is stated beside it")),
    (c2, Claim("C2", "three stages (initial erosion without surface settlement, slow settlement, collapse); "
                     "final pit an inverted cone", "qualitative",
               "baseline up to the horizon: onset (first grain eroded) < slow settlement (max settlement reaches "
               "leakage.settlement_threshold_diameters mean diameters) < collapse (break of the best two-segment "
               "line fit of the settlement from slow settlement to the horizon) < horizon; settlement at onset below "
               "the threshold; the slow stage the longest of the three spans (the paper's 'longest portion') and "
               "the collapse line steeper than the slow one; both pit flanks at the horizon at 10-60 deg (a cone, "
               "neither a flat trough nor a shaft) with the bottom within half the pit width of the axis")),
    (c3, Claim("C3", "before leakage, vertical stress grows with depth and is uniform at a given elevation",
               "qualitative",
               "bed stress map, cell rows above the crown (without the top row and the wall columns): Spearman "
               "rank correlation of row-mean sigma_zz with depth >= 0.9 and median within-row coefficient of "
               "variation <= 0.3 (our reading of 'increases' and 'essentially uniform')")),
    (c4, Claim("C4", "after onset, vertical stress low above the defect and high at the two shoulders",
               "qualitative",
               "baseline stress maps at 1/3, 2/3 of the horizon and at the horizon (the paper's Figure 9 b-d): "
               "sigma_zz above the opening at the shoulders' elevation < 0.5 x the mean of the two shoulder peaks "
               "(our reading of 'drops markedly'), with soil still above the opening at that elevation, one "
               "shoulder on each side, and each shoulder above its own initial stress ('increases on both sides')")),
    (c5, Claim("C5", "baseline shoulder peak falls and moves down", "77 -> 69 kPa; z 2.5 -> 2.0 m",
               "higher shoulder within 1.5 pipe diameters of the axis, from the stress maps at 1/3 and 2/3 of the "
               "horizon (the larger; Figure 9 b,c) to the horizon (Figure 9d): down by 5-20 % (paper 10.4 %, band "
               "half to twice it), lower at the horizon, the earlier within 77 kPa and the later within 69 kPa "
               "+- 20 % (the convergence study's particle-scale sensitivity of peak stresses)")),
    (c6, Claim("C6", "contacts fall in every direction; most in the horizontal sector", "R_H < R_V",
               "baseline at the horizon, contacts of the whole soil domain (also shown: the Figure 11 window, x "
               "1.5-6.5 m, z 0.5-3.5 m): R = N/N0 < 1 in every 5-deg bin with N0 > 0, and R_H < R_V (sector means "
               "over +-15 deg about 0/180 and 90/270 deg, normalised by the onset counts)")),
    (c7, Claim("C7", "max surface settlement grows with W: 17 cm vs 13 cm", "+32 %",
               "S_max(largest W) / S_max(smallest W) - 1 at the horizon within +16 % to +48 % (+32 % +- half of "
               "itself); not measurable when the effect is within the baseline replicates' spread of S_max")),
    (c8, Claim("C8", "larger W: peak vertical displacement earlier and faster", "qualitative",
               "up to the horizon: time at which the peak vertical displacement first reaches half the smallest "
               "case's maximum strictly decreasing with W, and the maximum rate of the 1 s moving average strictly "
               "increasing with W; not measurable when the time difference of the extreme openings is within the "
               "baseline replicates' spread of that time")),
    (c9, Claim("C9", "peak vertical stress surge similar for all W; final peak lower for larger W", "qualitative",
               "domain peak sigma_zz (1 s moving average): (max - min) / mean of the surges (maxima up to the "
               "horizon) <= 10 % (our reading of 'varies little'), and the value at the horizon strictly decreasing "
               "with W; not measurable when that decrease is within the baseline replicates' spread")),
    (c10, Claim("C10", "R_H and R_V fall monotonically with W; Delta_HV = R_V - R_H peaks at 15 cm",
                "peak at 15 cm",
                "whole-domain fabric at the horizon: R_H and R_V strictly decreasing with W and Delta_HV largest at "
                "the opening nearest 15 cm, an interior opening of the series; not measurable when that peak's "
                "margin is within the baseline replicates' spread of Delta_HV")),
    (c11, Claim("C11", "max settlement at GWL 4 m vs 0 m and vs 3 m", "+54.2 %, +16.8 %",
                "at the horizon: S_max(highest GWL) / S_max(GWL 0) - 1 within +27.1 % to +81.3 % and S_max(highest) / "
                "S_max(middle GWL) - 1 within +8.4 % to +25.2 % (paper values +- half of themselves); not measurable "
                "when the smaller effect is within the baseline replicates' spread of S_max")),
    (c12, Claim("C12", "domain peak vertical stress surges then declines",
                "GWL 4: 76->66, GWL 3: 67->60, GWL 0: 64->60 kPa",
                "1 s moving average, each GWL: value at the horizon < surge (maximum up to it); surge and fall "
                "both strictly larger for higher GWL; every surge and horizon value within +- 20 % of the paper's "
                "(the convergence study's particle-scale sensitivity of peak stresses); not measurable when the fall "
                "difference between GWL 3 and 0 m is within the baseline replicates' spread of the fall")),
    (c13, Claim("C13", "GWL 4 vs 0: contact retention falls, anisotropy grows; Delta_HV rising with GWL",
                "R_V -6.4 %, R_H -11.0 %, Delta_HV +38.2 %",
                "whole-domain fabric at the horizon, highest GWL vs GWL 0: R_V change within -9.6 % to -3.2 %, R_H "
                "within -16.5 % to -5.5 %, Delta_HV within +19.1 % to +57.3 % (paper +- half of itself), and "
                "Delta_HV strictly increasing with GWL; not measurable when the R_H change is within the baseline "
                "replicates' spread of R_H")),
    (c14, Claim("C14", "pit side-wall angle to the horizontal close to the internal friction angle", "~28.9 deg",
                "baseline pit at the horizon: mean flank angle within +- 5 deg of the model's own friction angle "
                "(the calibrated material's, else the direct-shear fit's; +- 5 deg is our reading of 'close to', "
                "the paper gives no tolerance)")),
]
TIMELESS = {"C1", "C3"}  # read on the shear tests and the bed, before any leakage
QUOTES = Q


def _judge(fn, template: Claim, study: Study, ev: Evaluation | None) -> Claim:
    c = Claim(**{k: getattr(template, k) for k in ("id", "claim", "paper_value", "criterion")})
    c.quote = QUOTES.get(c.id, "")
    if ev is not None:
        c.horizon, c.t_s = ev.horizon.name, ev.t
    try:
        res = fn(study) if template.id in TIMELESS else fn(ev)
        if not isinstance(res, Verdict):
            res = Verdict(*res)
        c.ours, c.value, c.band = res.ours, res.value, res.band
        if _not_measurable_note(res.effect, res.spread):
            c.verdict = "not measurable"
            c.ours += (f" -- not measurable: the effect ({100 * abs(res.effect):.1f} %) is within the baseline "
                       f"replicates' spread ({100 * res.spread:.1f} %)")
        else:
            c.verdict = "reproduced" if res.ok else "not reproduced"
    except NotApplicable as exc:
        c.ours, c.verdict = f"not applicable: {exc}", "not applicable"
    except Missing as exc:
        c.ours, c.verdict = f"not measurable: {exc}", "not measurable"
    return c


def evaluate_at(study: Study, horizon: Horizon) -> list[Claim]:
    """All fourteen claims at one horizon, in order."""
    ev = Evaluation(study, horizon)
    return [_judge(fn, template, study, ev) for fn, template in CLAIMS]


def evaluate(study: Study, horizon: Horizon | None = None) -> list[Claim]:
    """All fourteen claims at ``horizon``, by default at every horizon that can be fixed
    (calibrated first, then paper-steps); with none, the time-dependent claims are not
    measurable and say why."""
    if horizon is not None:
        return evaluate_at(study, horizon)
    verdict = "not measurable"
    try:
        hs = horizons(study)
        why = "no horizon could be fixed"
    except Missing as exc:
        hs, why = [], str(exc)
        if isinstance(exc, NotApplicable):  # e.g. no case of the paper's crown scene
            verdict = "not applicable"
    if not hs:
        out = []
        for fn, template in CLAIMS:
            if template.id in TIMELESS:
                out.append(_judge(fn, template, study, None))
            else:
                c = Claim(**{k: getattr(template, k) for k in ("id", "claim", "paper_value", "criterion")})
                c.quote = QUOTES.get(c.id, "")
                c.ours, c.verdict = f"{verdict}: {why}", verdict
                out.append(c)
        return out
    return [c for h in hs for c in evaluate_at(study, h)]


def state_table(study: Study, horizon: Horizon) -> list[dict]:
    """Per case at the horizon: max settlement, pit width, eroded mass, whether the pit
    reaches a side wall (the outermost surface bins settled beyond the threshold) and
    whether any surface bin has drained to the pipe crown."""
    g, crown = _geometry(study)
    rows = []
    for r in study.crown_runs():  # the others have a table of their own (defect_table)
        t = min(horizon.t, float(r.series("t")[-1]))
        x, h, h0 = r.surface_at(t)
        thr = _settlement_threshold(r)
        s = h0 - h
        rows.append({"case": " = ".join(r.names), "W_cm": 100 * r.W, "gwl_m": r.gwl, "t_s": t,
                     "max_settlement_m": r.at("max_settlement", t), "pit_width_m": r.at("pit_width", t),
                     "eroded_kg_per_m": r.at("removed_mass", t),
                     "pit_at_wall": bool(np.nan_to_num(s[0]) > thr or np.nan_to_num(s[-1]) > thr),
                     "drained_to_crown": bool(np.nanmin(h) <= crown + _mean_diameter(r))})
    return rows


# The claims that read one case on its own geometry; the others compare Table 3's crown
# cases (C5: the paper's crown-baseline numbers; C7-C13: the W and GWL series).
OWN_GEOMETRY = ("C2", "C4", "C6", "C14")


class _OneRun(Study):
    """A study whose baseline is one given run (a case with openings away from the crown),
    so the single-case claims read it on its own geometry."""

    def __init__(self, study: Study, run: Run):
        self.__dict__.update(study.__dict__)
        self._run = run

    def baseline(self) -> Run:
        return self._run


def defect_table(study: Study, horizon: Horizon) -> list[dict]:
    """Per case with an opening away from the crown (or several), at the horizon (or its
    end, if sooner): its openings, eroded mass, max settlement and where, the pit's
    centre, width and offsets from the pipe axis and the defect's vertical, and every
    claim read on its own geometry or "not applicable" with the reason."""
    g = study.geometry()
    rows = []
    for r in study.defect_runs():
        t = min(horizon.t, float(r.series("t")[-1]))
        x, h, h0 = r.surface_at(t)
        s = np.nan_to_num(h0 - h, nan=0.0)
        thr = _settlement_threshold(r)
        pit = ms.pit_metrics(x, s, threshold=thr)
        inside = np.flatnonzero(s > thr)
        centre = 0.5 * (x[inside[0]] + x[inside[-1]]) if inside.size else math.nan
        xa, _ = r.axis(g)
        ev = Evaluation(_OneRun(study, r), Horizon(horizon.name, t, horizon.rule))
        claims = {}
        for fn, template in CLAIMS:
            if template.id in TIMELESS:
                continue
            if template.id in OWN_GEOMETRY:
                claims[template.id] = _judge(fn, template, ev.study, ev)
            else:
                c = Claim(**{k: getattr(template, k) for k in ("id", "claim", "paper_value", "criterion")})
                c.verdict = "not applicable"
                c.ours = ("not applicable: it compares the paper's cases of Table 3, each with one opening at the "
                          "crown" + (", with the paper's crown-baseline stresses" if template.id == "C5" else
                                     ", along the W or GWL series") + "; this case's openings are at "
                          + ", ".join(f"{a:g}" for _, a in r.defects) + " deg")
                claims[template.id] = c
        rows.append({"case": " = ".join(r.names), "openings": r.defects, "gwl_m": r.gwl, "t_s": t,
                     "eroded_kg_per_m": r.at("removed_mass", t), "max_settlement_m": r.at("max_settlement", t),
                     "max_settlement_x_m": r.at("max_settlement_x", t), "pit_width_m": float(pit.width),
                     "pit_centre_x_m": float(centre), "pit_offset_pipe_m": float(centre - g["pipe_x"]),
                     "pit_offset_defect_m": float(centre - xa), "defect_axis_x_m": float(xa),
                     "claims": claims})
    return rows


def jam_table(study: Study) -> list[dict]:
    """Per case: realisations run, how many jammed at once (Run.opening_jammed) and their
    bed seeds. A jam is a result of the scene at that opening, reported with its count."""
    rows = []
    for r in study.runs:
        reps = study.replicates(r)
        jammed = [x for x in reps if x.opening_jammed()]
        rows.append({"case": " = ".join(r.names), "W_cm": 100 * r.W, "gwl_m": r.gwl, "realisations": len(reps),
                     "jammed": len(jammed), "seeds": [x.seed for x in reps],
                     "jammed_seeds": [x.seed for x in jammed]})
    return rows


def write_csv(claims, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for c in claims:
            w.writerow(c.row())
    return path


def _md_cell(s):
    if isinstance(s, float):
        s = "" if not math.isfinite(s) else f"{s:.4g}"
    return str(s).replace("|", "\\|").replace("\n", " ")


MD_COLUMNS = ("id", "claim", "paper_value", "ours", "verdict")


def markdown_table(claims, columns=MD_COLUMNS) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for c in claims:
        lines.append("| " + " | ".join(_md_cell(getattr(c, k)) for k in columns) + " |")
    return "\n".join(lines)


def _is_paper_scene(study: Study) -> bool:
    g = study.geometry()
    return (math.isclose(g["width"], 8.0) and math.isclose(g["height"], 4.0)
            and math.isclose(g["pipe_diameter"], 1.0) and math.isclose(g["pipe_z"], 1.0))


def write_markdown(claims, path, title="Claims C1-C14", study: Study | None = None):
    """claims.md: a table per horizon, what changed between them, the state of every case
    at each horizon, and every criterion with the paper's sentence beside it."""
    by_h: dict = {}
    for c in claims:
        by_h.setdefault(c.horizon, []).append(c)
    parts = [f"# {title}", ""]
    if study is not None and not _is_paper_scene(study):
        parts += ["> **This profile's scene is not the paper's** (8 x 4 m box, 1 m pipe centred 1 m above the "
                  "bottom): the paper's numbers do not apply to it, and the verdicts below only show that the chain "
                  "runs. They mean nothing about the paper's claims.", ""]
    parts += ["Every value under \"ours\" is measured on this profile's artefacts (leakdem.report.claims); the "
              "criteria, the paper's sentences and the bands' sources are listed at the end.", ""]
    hz = {}
    if study is not None:
        try:
            hz = {h.name: h for h in horizons(study)}
        except Missing:
            hz = {}
    for name, cs in by_h.items():
        counts = {v: sum(c.verdict == v for c in cs) for v in VERDICTS}
        t = cs[0].t_s
        head = f"## At the {name.replace('_', '-')} horizon" if name else "## Without a horizon"
        parts += [head + (f" (t = {t:.3g} s)" if math.isfinite(t) else ""), ""]
        if name in hz:
            h = hz[name]
            parts += [f"Fixed by: {h.rule}."
                      + (f" Replicate horizons: {', '.join(f'{x:.3g}' for x in h.replicate_times)} s."
                         if len(h.replicate_times) > 1 else ""), ""]
        parts += [", ".join(f"{n} {v}" for v, n in counts.items()) + ".", "", markdown_table(cs), ""]
        if study is not None and name in hz:
            rows = state_table(study, hz[name])
            parts += ["State of every case at this horizon:", "",
                      "| case | W (cm) | GWL (m) | max settlement (m) | pit width (m) | eroded (kg/m) | pit at a side wall | "
                      "surface drained to the crown |", "|---|---|---|---|---|---|---|---|"]
            parts += [f"| {r['case']} | {r['W_cm']:.0f} | {r['gwl_m']:g} | {r['max_settlement_m']:.3g} | "
                      f"{r['pit_width_m']:.3g} | {r['eroded_kg_per_m']:.4g} | {'yes' if r['pit_at_wall'] else 'no'} | "
                      f"{'yes' if r['drained_to_crown'] else 'no'} |" for r in rows]
            parts.append("")
    if study is not None and study.defect_runs() and hz:
        h = hz.get("calibrated") or next(iter(hz.values()))
        rows = defect_table(study, h)
        parts += [f"## Cases with openings away from the crown (at the {h.name.replace('_', '-')} horizon, "
                  f"t = {h.t:.3g} s, or their end)", "",
                  "These cases are not in the tables above: the paper's claims are about its crown cases. Angles "
                  "are from the crown, positive towards +x; the pit's centre is the middle of the surface bins "
                  "settled beyond the threshold; offsets are from the pipe axis and from the vertical through the "
                  "defect's mouth.", "",
                  "| case | openings (m, deg) | GWL (m) | t (s) | eroded (kg/m) | max settlement (m) at x (m) | "
                  "pit width (m) | pit centre x (m) | from the pipe axis (m) | from the defect's vertical (m) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        parts += [f"| {r['case']} | {'; '.join(f'{w:.3g} at {a:g}' for w, a in r['openings'])} | {r['gwl_m']:g} | "
                  f"{r['t_s']:.3g} | {r['eroded_kg_per_m']:.4g} | {r['max_settlement_m']:.3g} at "
                  f"{r['max_settlement_x_m']:.3g} | {r['pit_width_m']:.3g} | {r['pit_centre_x_m']:.3g} | "
                  f"{r['pit_offset_pipe_m']:+.3g} | {r['pit_offset_defect_m']:+.3g} |" for r in rows]
        parts += ["", "The claims on these cases: C2, C4, C6 and C14 read each case on its own geometry (the pit "
                  "about the defect's vertical, the stress above the defect's mouth); the others are not "
                  "applicable.", "", "| case | id | ours | verdict |", "|---|---|---|---|"]
        parts += [f"| {r['case']} | {cid} | {_md_cell(c.ours)} | {c.verdict} |"
                  for r in rows for cid, c in r["claims"].items()]
        parts.append("")
    if study is not None and study.runs:
        parts += ["## Openings that jammed", "",
                  "A realisation jams when no grain leaves through the opening in the second half of the first "
                  "0.5 s (docs/jamming.md). Jammed baseline replicates are kept out of the replicate spread "
                  "(they are the other outcome, not noise of the flowing one) and counted here.", "",
                  "| case | W (cm) | GWL (m) | realisations (bed seeds) | jammed | seeds jammed |", "|---|---|---|---|---|---|"]
        parts += [f"| {r['case']} | {r['W_cm']:.0f} | {r['gwl_m']:g} | {r['realisations']} "
                  f"({', '.join(map(str, r['seeds']))}) | {r['jammed']}/{r['realisations']} | "
                  f"{', '.join(map(str, r['jammed_seeds'])) or '-'} |" for r in jam_table(study)]
        parts.append("")
    if len(by_h) > 1:
        names = list(by_h)
        a, b = by_h[names[0]], by_h[names[1]]
        changed = [(x.id, x.verdict, y.verdict) for x, y in zip(a, b) if x.verdict != y.verdict]
        parts += [f"## Verdicts that differ between the {names[0]} and {names[1]} horizons", ""]
        parts += [f"- {i}: {va} at the {names[0]} horizon, {vb} at the {names[1]}" for i, va, vb in changed] or ["- none"]
        parts.append("")
    parts += ["## Criteria", "", "| id | criterion | the paper |", "|---|---|---|"]
    first = next(iter(by_h.values())) if by_h else []
    parts += [f"| {c.id} | {_md_cell(c.criterion)} | {_md_cell(c.quote)} |" for c in first]
    parts += ["", f"Trend claims are judged against the spread (range over mean) of at least {MIN_REPLICATES} "
              "replicates of the baseline whose opening flowed, each on its own bed seed; with fewer the spread is "
              "reported as not measured and the trend is judged on its own.", ""]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts))
    return path


# What each claim's plotted value is (the Verdict's ``value``).
VALUE_LABELS = {"C2": "slow stage / leakage time (-)", "C4": "above defect / shoulders (-)",
                "C5": "shoulder fall (-)", "C6": "R_V - R_H, domain (-)", "C7": "S(17) / S(13) - 1 (-)",
                "C8": "relative lead of the largest W (-)", "C9": "surge spread (-)",
                "C10": "Delta_HV margin at 15 cm (-)", "C11": "S(GWL 4) / S(GWL 0) - 1 (-)",
                "C12": "GWL 3 m fall (-)", "C13": "R_H change GWL 4 vs 0 (-)", "C14": "flank - friction angle (deg)"}


def plot_against_horizon(study: Study, path, n: int = 15):
    """Each claim's measured value against the evaluation horizon, from a quarter to twice
    the calibrated one (capped at the run's end), its band shaded; vertical lines at the
    calibrated and the paper-steps horizons."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hs = {h.name: h for h in horizons(study)}
    if "calibrated" not in hs:
        raise Missing("no calibrated horizon")
    t_h = hs["calibrated"].t
    t_end = min(float(r.series("t")[-1]) for r in study.runs)
    ts = np.linspace(0.25 * t_h, min(2.0 * t_h, t_end), n)
    timed = [(fn, c) for fn, c in CLAIMS if c.id not in TIMELESS]
    vals = {c.id: [] for _, c in timed}
    verdicts = {c.id: [] for _, c in timed}
    bands, last = {}, {}
    for t in ts:
        ev = Evaluation(study, Horizon("probe", float(t), ""))
        for fn, template in timed:
            c = _judge(fn, template, study, ev)
            vals[c.id].append(c.value)
            verdicts[c.id].append(c.verdict)
            bands[c.id] = c.band
            last[c.id] = c
    fig, axes = plt.subplots(3, 4, figsize=(14, 9), sharex=True)
    for ax, (_, c) in zip(axes.flat, timed):
        y = np.array(vals[c.id], float)
        ax.plot(ts / t_h, y, "k-", lw=1)
        ok = np.array([v == "reproduced" for v in verdicts[c.id]])
        nm = np.array([v == "not measurable" for v in verdicts[c.id]])
        ax.plot(ts[ok] / t_h, y[ok], "o", color="tab:green", ms=4, label="reproduced")
        ax.plot(ts[~ok & ~nm] / t_h, y[~ok & ~nm], "x", color="tab:red", ms=4, label="not reproduced")
        ax.plot(ts[nm] / t_h, y[nm], "s", mfc="none", color="tab:grey", ms=4, label="not measurable")
        lo, hi = bands.get(c.id, (math.nan, math.nan))
        if math.isfinite(lo) or math.isfinite(hi):
            fin = y[np.isfinite(y)]
            ylo = lo if math.isfinite(lo) else (fin.min() if fin.size else 0.0)
            yhi = hi if math.isfinite(hi) else (fin.max() if fin.size else 1.0)
            ax.axhspan(ylo, yhi, color="tab:green", alpha=0.12)
        ax.axvline(1.0, color="tab:blue", ls="--", lw=1)
        if "paper_steps" in hs:
            ax.axvline(hs["paper_steps"].t / t_h, color="tab:orange", ls=":", lw=1)
        ax.set_title(f"{c.id}: {c.claim[:38]}", fontsize=8)
        ax.set_ylabel(VALUE_LABELS.get(c.id, ""), fontsize=7)
        ax.tick_params(labelsize=7)
        if not np.isfinite(y).any():
            why = last[c.id].ours  # at the latest probe, "not measurable: ..."
            ax.text(0.5, 0.5, "not measurable:\n" + why[16:90], ha="center", va="center",
                    fontsize=6, wrap=True, transform=ax.transAxes)
    for ax in axes.flat[len(timed):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=6, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("evaluation time / calibrated horizon (-)", fontsize=8)
    fig.suptitle(f"Claims against the evaluation horizon (calibrated t = {t_h:.3g} s, dashed; paper steps dotted); "
                 "green band: the criterion", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
