"""The claims table: C1-C14 of SPEC Sec. 4, each measured on the artefacts.

Every "ours" value is computed here from the HDF5 artefacts; nothing is typed in. Each
claim states its criterion. Verdicts: ``reproduced``, ``not reproduced``, or ``not
measurable`` (an input is missing: the reason is given in "ours").

Which cases are compared is read from the artefacts (see :class:`.study.Study`): the
baseline is case 2 of Table 3 (W = 15 cm, GWL = 4 m), the W series the openings at the
baseline water level, the GWL series the water levels at the baseline opening. "Final"
values are those at the end of the run (the paper's 3e6 steps); "surge" values are
maxima over the run.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .study import Missing, Run, Study

__all__ = ["Claim", "evaluate", "write_csv", "write_markdown", "COLUMNS", "VERDICTS"]

COLUMNS = ("id", "claim", "paper_value", "ours", "criterion", "verdict")
VERDICTS = ("reproduced", "not reproduced", "not measurable")

LAB_PHI = 28.9          # deg, Table 1
FINAL_FRACTION = 0.1    # "final" stress: mean over the last 10 % of samples (noise)


@dataclass
class Claim:
    id: str
    claim: str
    paper_value: str
    criterion: str
    ours: str = ""
    verdict: str = "not measurable"

    def row(self) -> dict:
        return {k: getattr(self, k) for k in COLUMNS}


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


def _interp_at(run: Run, name, t):
    return float(np.interp(t, run.series("t"), run.series(name)))


# ---- the claims ----------------------------------------------------------------------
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
    return (f"{material}; Table 2's own angle {phi_t2:.2f} deg (c = {float(s.get('cohesion_pa', math.nan)) / 1e3:.2f}"
            f" kPa); |phi - 30.65| = {abs(phi - paper_phi):.2f} deg (tolerance {tol:g}), |phi - 28.9| = "
            f"{abs(phi - LAB_PHI):.2f} deg (paper's acceptance 2)"), ok


def c2(study):
    b = study.baseline()
    st = b.group_attrs("stages")
    t0, t1, t2 = (float(st.get(k, math.nan)) for k in ("t_onset", "t_slow", "t_collapse"))
    pit = b.group_attrs("pit")
    g, _ = _geometry(study)
    aL, aR = float(pit.get("angle_left", math.nan)), float(pit.get("angle_right", math.nan))
    xb = float(pit.get("x_bottom", math.nan))
    S = b.series("max_settlement")
    t = b.series("t")
    s_onset = float(np.interp(t0, t, S)) if math.isfinite(t0) else math.nan
    thr = float(b.config().get("leakage", {}).get("settlement_threshold_diameters", 1.0))
    pc = b.config().get("particles", {})
    d = (pc.get("r_min", 0.006) + pc.get("r_max", 0.009)) * pc.get("particle_scale", b.attrs.get("particle_scale", 1.0))
    staged = all(math.isfinite(v) for v in (t0, t1, t2)) and t0 < t1 < t2
    quiet = math.isfinite(s_onset) and s_onset < thr * d
    half = 0.5 * float(b.final("pit_width")) if b.has("series/pit_width") else 0.25 * g["width"]
    cone = all(math.isfinite(a) and 10.0 <= a <= 60.0 for a in (aL, aR)) and abs(xb - g["pipe_x"]) <= max(half, 1e-9)
    ours = (f"t_onset {t0:.3g} s, t_slow {t1:.3g} s, t_collapse {t2:.3g} s; settlement at onset "
            f"{s_onset:.3g} m (threshold {thr * d:.3g} m); flanks {aL:.1f} / {aR:.1f} deg, "
            f"bottom at x = {xb:.3g} m (axis {g['pipe_x']:g} m)")
    return ours, staged and quiet and cone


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


def c4(study):
    b = study.baseline()
    snaps = b.snapshots()
    mids = [s for s in snaps[1:-1]] or snaps[1:]
    if not mids:
        raise Missing("needs a snapshot after the onset")
    g, crown = _geometry(study)
    half = max(0.5 * b.W_model, 1e-9) if math.isfinite(b.W_model) else 0.05 * g["width"]
    ratios = []
    for s in mids:
        d = b.snapshot(s["name"], "sx", "sz", "szz")
        t = float(s["t"])
        zl, zr = _interp_at(b, "shoulder_left_z", t), _interp_at(b, "shoulder_right_z", t)
        xl, xr = _interp_at(b, "shoulder_left_x", t), _interp_at(b, "shoulder_right_x", t)
        sl, sr = _interp_at(b, "shoulder_left_szz", t), _interp_at(b, "shoulder_right_szz", t)
        row = int(np.argmin(np.abs(d["sz"] - 0.5 * (zl + zr))))
        cols = np.abs(d["sx"] - g["pipe_x"]) <= max(half, 0.5 * float(np.median(np.diff(d["sx"]))))
        above = float(np.nanmean(d["szz"][row, cols]))
        sides = xl < g["pipe_x"] < xr
        ratios.append((s.get("label", s["name"]), above / (0.5 * (sl + sr)), sides))
    ok = all(r < 0.5 and sides for _, r, sides in ratios)
    ours = "; ".join(f"{lab}: sigma_zz above the defect / shoulder mean = {r:.2f}"
                     f"{'' if sides else ' (shoulders not on both sides)'}" for lab, r, sides in ratios)
    return ours, ok


def _shoulder(run: Run):
    t = run.series("t")
    L, R = run.series("shoulder_left_szz"), run.series("shoulder_right_szz")
    zL, zR = run.series("shoulder_left_z"), run.series("shoulder_right_z")
    use_left = np.nan_to_num(L, nan=-np.inf) >= np.nan_to_num(R, nan=-np.inf)
    peak = np.where(use_left, L, R)
    z = np.where(use_left, zL, zR)
    return t, peak, z


def c5(study):
    b = study.baseline()
    t, peak, z = _shoulder(b)
    i = int(np.nanargmax(peak))
    p_max, z_max = float(peak[i]), float(z[i])
    n = max(1, int(round(FINAL_FRACTION * peak.size)))
    p_end, z_end = float(np.nanmean(peak[-n:])), float(np.nanmean(z[-n:]))
    drop = 1.0 - p_end / p_max
    ok = (0.05 <= drop <= 0.20 and z_end < z_max and abs(p_max / 77e3 - 1) <= 0.2
          and abs(p_end / 69e3 - 1) <= 0.2)
    return (f"{_kpa(p_max)} at z = {z_max:.2f} m (t = {t[i]:.3g} s) -> {_kpa(p_end)} at z = {z_end:.2f} m "
            f"at the end; drop {100 * drop:.1f} %"), ok


def c6(study):
    b = study.baseline()
    c0 = b.data("fabric/counts0").astype(float)
    c = np.atleast_2d(b.data("fabric/counts")).astype(float)[-1]
    sel = c0 > 0
    Rb = c[sel] / c0[sel]
    RH, RV = b.final("R_H"), b.final("R_V")
    ok = bool(np.all(Rb < 1.0)) and RH < RV
    return (f"per-bin R = N/N0 at the end in [{Rb.min():.3f}, {Rb.max():.3f}]; R_H = {RH:.3f}, "
            f"R_V = {RV:.3f}"), ok


def _two_W(study):
    runs = study.w_series()
    if len(runs) < 2:
        raise Missing(f"needs at least two openings at the baseline water level; found {len(runs)}")
    return runs


def c7(study):
    runs = _two_W(study)
    lo, hi = runs[0], runs[-1]
    s_lo, s_hi = lo.final("max_settlement"), hi.final("max_settlement")
    if not s_lo > 0:
        raise Missing(f"{lo.label}: no settlement at the end (max_settlement = {s_lo:.3g} m)")
    r = s_hi / s_lo - 1
    return (f"S(W={100 * hi.W:.0f} cm) = {s_hi:.3g} m, S(W={100 * lo.W:.0f} cm) = {s_lo:.3g} m: "
            f"{_pct(r)}"), 0.16 <= r <= 0.48


def _level_time(t, y, level):
    k = np.nonzero(y >= level)[0]
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def c8(study):
    runs = _two_W(study)
    level = 0.5 * min(float(np.nanmax(r.series("peak_disp"))) for r in runs)
    if not level > 0:
        raise Missing("peak vertical displacement never rises above zero")
    times, rates = [], []
    for r in runs:
        t, y = r.series("t"), r.series("peak_disp")
        times.append(_level_time(t, y, level))
        k = max(1, y.size // 20)
        ys = np.convolve(y, np.ones(k) / k, mode="same")
        rates.append(float(np.nanmax(np.gradient(ys, t))))
    ok = _monotone(times, True) and _monotone(rates, False)
    ours = "; ".join(f"W={100 * r.W:.0f} cm: t({level:.3g} m) = {ti:.3g} s, max rate {ra:.3g} m/s"
                     for r, ti, ra in zip(runs, times, rates))
    return ours, ok


def _surge_final(run):
    y = run.series("peak_szz")
    return float(np.nanmax(y)), run.final("peak_szz", FINAL_FRACTION)


def c9(study):
    runs = _two_W(study)
    sf = [_surge_final(r) for r in runs]
    surges = np.array([s for s, _ in sf])
    finals = [f for _, f in sf]
    spread = float((surges.max() - surges.min()) / surges.mean())
    ok = spread <= 0.10 and _monotone(finals, True)
    ours = "; ".join(f"W={100 * r.W:.0f} cm: surge {_kpa(s)}, final {_kpa(f)}" for r, (s, f) in zip(runs, sf))
    return ours + f"; surge spread {100 * spread:.1f} %", ok


def c10(study):
    runs = _two_W(study)
    if len(runs) < 3:
        raise Missing(f"a peak of Delta_HV needs at least three openings; found {len(runs)}")
    RH = [r.final("R_H") for r in runs]
    RV = [r.final("R_V") for r in runs]
    D = [r.final("delta_HV") for r in runs]
    ws = [r.W for r in runs]
    k = int(np.argmax(D))
    target = int(np.argmin([abs(w - 0.15) for w in ws]))
    interior = 0 < target < len(ws) - 1
    ok = _monotone(RH) and _monotone(RV) and k == target and interior
    ours = "; ".join(f"W={100 * w:.0f} cm: R_H {a:.3f}, R_V {b:.3f}, Delta_HV {c:.3f}"
                     for w, a, b, c in zip(ws, RH, RV, D))
    return ours + f"; Delta_HV peaks at {100 * ws[k]:.0f} cm", ok


def _gwl_triplet(study):
    runs = study.gwl_series()
    dry = [r for r in runs if not r.water]
    wet = [r for r in runs if r.water]
    if not dry:
        raise Missing("needs a case without water (gwl = 0) at the baseline opening")
    if len(wet) < 2:
        raise Missing(f"needs two water levels above 0 at the baseline opening; found {len(wet)}")
    return dry[0], wet[0], wet[-1]


def c11(study):
    dry, mid, top = _gwl_triplet(study)
    S0, S3, S4 = (r.final("max_settlement") for r in (dry, mid, top))
    if not (S0 > 0 and S3 > 0):
        raise Missing("a lower water level has no settlement at the end")
    a, b = S4 / S0 - 1, S4 / S3 - 1
    ok = 0.271 <= a <= 0.813 and 0.084 <= b <= 0.252
    return (f"S(GWL {top.gwl:g} m) = {S4:.3g} m vs GWL {dry.gwl:g} m: {_pct(a)}, vs GWL {mid.gwl:g} m: "
            f"{_pct(b)}"), ok


PAPER_C12 = ((76e3, 66e3), (67e3, 60e3), (64e3, 60e3))  # GWL 4, 3, 0


def c12(study):
    dry, mid, top = _gwl_triplet(study)
    vals = [_surge_final(r) for r in (top, mid, dry)]
    decline = all(f < s for s, f in vals)
    surges = [s for s, _ in vals]
    drops = [s - f for s, f in vals]
    order = surges[0] > surges[1] > surges[2] and drops[0] > drops[1] > drops[2]
    within = all(abs(s / ps - 1) <= 0.2 and abs(f / pf - 1) <= 0.2 for (s, f), (ps, pf) in zip(vals, PAPER_C12))
    ours = "; ".join(f"GWL {r.gwl:g} m: {_kpa(s)} -> {_kpa(f)}" for r, (s, f) in zip((top, mid, dry), vals))
    return ours, decline and order and within


def c13(study):
    dry, mid, top = _gwl_triplet(study)
    runs = study.gwl_series()
    rv = top.final("R_V") / dry.final("R_V") - 1
    rh = top.final("R_H") / dry.final("R_H") - 1
    d0 = dry.final("delta_HV")
    if d0 == 0:
        raise Missing("Delta_HV is 0 without water, so its relative change is undefined")
    dd = top.final("delta_HV") / d0 - 1
    rising = _monotone([r.final("delta_HV") for r in runs], False)
    ok = (-0.096 <= rv <= -0.032 and -0.165 <= rh <= -0.055 and 0.191 <= dd <= 0.573 and rising)
    return (f"GWL {top.gwl:g} vs {dry.gwl:g} m: R_V {_pct(rv)}, R_H {_pct(rh)}, Delta_HV {_pct(dd)}; "
            f"Delta_HV {'rises' if rising else 'does not rise'} monotonically with GWL"), ok


def c14(study):
    b = study.baseline()
    a = b.group_attrs("pit")
    ang = float(a.get("angle_mean", math.nan))
    if not math.isfinite(ang):
        raise Missing("the final pit has no measurable flank angle")
    extra = ""
    try:
        phi = float(study.shear_summary()["friction_angle_deg"])
        extra = f"; our direct-shear phi = {phi:.1f} deg"
    except (Missing, KeyError):
        pass
    return (f"mean flank angle {ang:.1f} deg (left {float(a.get('angle_left', math.nan)):.1f}, right "
            f"{float(a.get('angle_right', math.nan)):.1f}){extra}"), abs(ang - LAB_PHI) <= 5.0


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
               "baseline: t_onset < t_slow < t_collapse all reached; max settlement at t_onset below the "
               "settlement threshold (leakage.settlement_threshold_diameters mean diameters); both final pit "
               "flanks at 10-60 deg to the horizontal and the pit bottom within half the pit width of the pipe axis")),
    (c3, Claim("C3", "before leakage, vertical stress grows with depth and is uniform at a given elevation",
               "qualitative",
               "bed stress map, cell rows above the crown (without the top row and the wall columns): Spearman "
               "rank correlation of row-mean sigma_zz with depth >= 0.9 and median within-row coefficient of "
               "variation <= 0.3")),
    (c4, Claim("C4", "after onset, vertical stress low above the defect and high at the two shoulders",
               "qualitative",
               "baseline snapshots between onset and end: sigma_zz above the opening, at the shoulders' "
               "elevation, < 0.5 x the mean of the two shoulder peaks, with one shoulder on each side of the axis")),
    (c5, Claim("C5", "baseline shoulder peak falls and moves down", "77 -> 69 kPa; z 2.5 -> 2.0 m",
               "higher shoulder: final (mean of the last 10 % of samples) below the maximum by 5-20 % (paper "
               "10.4 %), its height lower at the end than at the maximum, maximum within 77 kPa +- 20 % and "
               "final within 69 kPa +- 20 %")),
    (c6, Claim("C6", "contacts fall in every direction; most in the horizontal sector", "R_H < R_V",
               "baseline fabric at the end: R = N/N0 < 1 in every 5-deg bin with N0 > 0, and R_H < R_V")),
    (c7, Claim("C7", "max surface settlement grows with W: 17 cm vs 13 cm", "+32 %",
               "S_max(largest W) / S_max(smallest W) - 1 at the end within +16 % to +48 % (+32 % +- 16 points; "
               "positive, i.e. growing with W)")),
    (c8, Claim("C8", "larger W: peak vertical displacement earlier and faster", "qualitative",
               "time at which the peak vertical displacement first reaches half the smallest case's maximum "
               "strictly decreasing with W, and the maximum rate of the smoothed curve strictly increasing with W")),
    (c9, Claim("C9", "peak vertical stress surge similar for all W; final peak lower for larger W", "qualitative",
               "domain peak sigma_zz: (max - min) / mean of the surges (maxima over time) <= 10 %, and final "
               "value (mean of the last 10 % of samples) strictly decreasing with W")),
    (c10, Claim("C10", "R_H and R_V fall monotonically with W; Delta_HV = R_V - R_H peaks at 15 cm",
                "peak at 15 cm",
                "final R_H and R_V strictly decreasing with W and Delta_HV largest at the opening nearest 15 cm, "
                "which must be an interior opening of the series")),
    (c11, Claim("C11", "max settlement at GWL 4 m vs 0 m and vs 3 m", "+54.2 %, +16.8 %",
                "S_max(highest GWL) / S_max(GWL 0) - 1 within +27.1 % to +81.3 % and S_max(highest) / "
                "S_max(middle GWL) - 1 within +8.4 % to +25.2 % (paper values +- 50 % of themselves)")),
    (c12, Claim("C12", "domain peak vertical stress surges then declines",
                "GWL 4: 76->66, GWL 3: 67->60, GWL 0: 64->60 kPa",
                "each GWL: final (mean of the last 10 % of samples) < surge (maximum); surge and drop both "
                "strictly larger for higher GWL; every surge and final value within +- 20 % of the paper's")),
    (c13, Claim("C13", "GWL 4 vs 0: contact retention falls, anisotropy grows; Delta_HV rising with GWL",
                "R_V -6.4 %, R_H -11.0 %, Delta_HV +38.2 %",
                "final values, highest GWL vs GWL 0: R_V change within -9.6 % to -3.2 %, R_H within -16.5 % to "
                "-5.5 %, Delta_HV within +19.1 % to +57.3 % (paper +- 50 %), and Delta_HV strictly increasing with GWL")),
    (c14, Claim("C14", "pit side-wall angle to the horizontal close to the internal friction angle", "~28.9 deg",
                "baseline final pit: mean flank angle within 28.9 +- 5 deg")),
]


def evaluate(study: Study) -> list[Claim]:
    """All fourteen claims, in order."""
    out = []
    for fn, template in CLAIMS:
        c = Claim(**template.row() | {"ours": "", "verdict": "not measurable"})
        try:
            ours, ok = fn(study)
            c.ours, c.verdict = ours, ("reproduced" if ok else "not reproduced")
        except Missing as exc:
            c.ours, c.verdict = f"not measurable: {exc}", "not measurable"
        out.append(c)
    return out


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
    return str(s).replace("|", "\\|").replace("\n", " ")


def markdown_table(claims) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for c in claims:
        lines.append("| " + " | ".join(_md_cell(getattr(c, k)) for k in COLUMNS) + " |")
    return "\n".join(lines)


def write_markdown(claims, path, title="Claims C1-C14"):
    counts = {v: sum(c.verdict == v for c in claims) for v in VERDICTS}
    text = (f"# {title}\n\nEvery value under \"ours\" is measured on this profile's artefacts "
            "(leakdem.report.claims). " + ", ".join(f"{n} {v}" for v, n in counts.items()) + ".\n\n"
            + markdown_table(claims) + "\n")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path
