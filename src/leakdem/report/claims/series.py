"""The W and GWL series: C7-C10 (openings 13, 15, 17 cm at GWL 4 m) and C11-C13 (water
levels 0, 3, 4 m at the 15 cm opening).

Each case has one realisation but the baseline, so a case's noise is the baseline's
relative replicate spread (uncertainty.py); the peak stress is read under the evaluation's
peak rule (horizon.PEAK_RULES: the paper's peak above the pipe by default)."""
from __future__ import annotations

import math

import numpy as np

from ..horizon import smoothing_window
from ..study import Missing
from .core import Evaluation, Verdict, kpa, monotone, pct, peak_at, peak_surge, retention, settlement
from .uncertainty import change, single

PAPER_C7 = 0.32                       # S(17 cm) / S(13 cm) - 1, Sec. 3.3.1
PAPER_C11 = (0.542, 0.168)            # S(GWL 4) vs GWL 0 and vs GWL 3, Sec. 3.3.2
PAPER_C12 = ((76e3, 66e3), (67e3, 60e3), (64e3, 60e3))   # GWL 4, 3, 0: surge -> later (Pa), Sec. 3.3.2
PAPER_C13 = (-0.064, -0.110, 0.382)   # R_V, R_H, Delta_HV, GWL 4 vs 0 m, Sec. 3.3.2


def _two_W(study):
    runs = study.w_series()
    if len(runs) < 2:
        raise Missing(f"needs at least two openings at the baseline water level; found {len(runs)}")
    return runs


def _gwl_triplet(study):
    runs = study.gwl_series()
    dry = [r for r in runs if not r.water]
    wet = [r for r in runs if r.water]
    if not dry:
        raise Missing("needs a case without water (gwl = 0) at the baseline opening")
    if len(wet) < 2:
        raise Missing(f"needs two water levels above 0 at the baseline opening; found {len(wet)}")
    return dry[0], wet[0], wet[-1]


def _signed(bands, note):
    """Why a set of changes cannot be judged: an unmeasured band, or one holding zero."""
    if not all(b.measured for b in bands):
        return f"the uncertainty is not measured ({note})"
    if not all(b.signed() for b in bands):
        return "a change is within its uncertainty of zero: its sign is not established"
    return ""


def c7(ev: Evaluation):
    runs = _two_W(ev.study)
    lo, hi = runs[0], runs[-1]
    s_lo, s_hi = settlement(lo, ev.t), settlement(hi, ev.t)
    if not s_lo > 0:
        raise Missing(f"{lo.label}: no settlement at the horizon (max_settlement = {s_lo:.3g} m)")
    r = s_hi / s_lo - 1
    sp, note = ev.spread(settlement)
    band = change(r, sp, note, ev.disc, "max_settlement")
    ok = band.contains(PAPER_C7) and r > 0
    return Verdict(f"S(W={100 * hi.W:.0f} cm) = {s_hi:.3g} m, S(W={100 * lo.W:.0f} cm) = {s_lo:.3g} m: "
                   f"{pct(r)}; {note}", ok, r, band.u, PAPER_C7, r, sp, _signed([band], note),
                   band.text(100, "%", sign=True), 0.16 <= r <= 0.48)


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
    ok = monotone(times, True) and monotone(rates, False)
    effect = (times[0] - times[-1]) / times[0] if times[0] else None
    sp, note = ev.spread(lambda r, t: _level_time(*r.until("peak_disp", t), level))
    ours = "; ".join(f"W={100 * r.W:.0f} cm: t({level:.3g} m) = {ti:.3g} s, max rate {ra:.3g} m/s"
                     for r, ti, ra in zip(runs, times, rates))
    return Verdict(ours + f"; {note}", ok, effect if effect is not None else math.nan, sp if sp is not None else math.nan,
                   0.0, effect, sp, uncertainty="qualitative: the lead of the largest opening against the replicates' "
                                                "spread of the level time")


def c9(ev: Evaluation):
    runs = _two_W(ev.study)
    rule = ev.peak_rule
    b = ev.study.baseline()
    surges = np.array([peak_surge(r, ev.t, rule) for r in runs])
    finals = [peak_at(r, ev.t, rule) for r in runs]
    spread = float((surges.max() - surges.min()) / surges.mean())
    sp_s, note_s = ev.spread(lambda r, t: peak_surge(r, t, rule))
    s_b = peak_surge(b, ev.t, rule)
    # "Varies little": every opening's surge within the baseline's surge +- its replicates'
    # range (a discretisation bias is shared by every case at one particle size).
    similar = sp_s is not None and all(abs(s - s_b) <= sp_s * abs(s_b) for s in surges)
    ok = similar and monotone(finals, True)
    effect = (finals[0] - finals[-1]) / finals[0]
    sp_f, note_f = ev.spread(lambda r, t: peak_at(r, t, rule))
    ours = "; ".join(f"W={100 * r.W:.0f} cm: surge {kpa(s)}, at the horizon {kpa(f)}"
                     for r, s, f in zip(runs, surges, finals))
    ours += (f"; surge spread {100 * spread:.1f} % against the baseline's replicate range "
             + (f"{100 * sp_s:.1f} %" if sp_s is not None else "(unmeasured)") + f" ({note_s}); peak: {rule}; "
             f"later values {'fall' if monotone(finals, True) else 'do not fall'} with W; {note_f} (at the horizon)")
    return Verdict(ours, ok, spread, sp_s if sp_s is not None else math.nan, 0.0, effect, sp_f,
                   "" if sp_s is not None else f"the surge's replicate spread: {note_s}",
                   f"surges +- the baseline's replicate range {100 * sp_s:.1f} %" if sp_s is not None else "unmeasured",
                   spread <= 0.10 and monotone(finals, True))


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
    ok = monotone(RH) and monotone(RV) and k == target and interior
    others = [d for i, d in enumerate(D) if i != target]
    effect = (D[target] - max(others)) / abs(D[target]) if D[target] else None
    sp, note = ev.spread(lambda r, t: retention(r, t)[3])
    sph, _ = ev.range_(lambda r, t: retention(r, t)[1])
    spv, _ = ev.range_(lambda r, t: retention(r, t)[2])
    steps = ""
    if sph is not None and spv is not None:
        small = [f"R_H {100 * ws[i]:.0f}->{100 * ws[i + 1]:.0f} cm" for i in range(len(ws) - 1)
                 if abs(RH[i + 1] - RH[i]) <= sph]
        small += [f"R_V {100 * ws[i]:.0f}->{100 * ws[i + 1]:.0f} cm" for i in range(len(ws) - 1)
                  if abs(RV[i + 1] - RV[i]) <= spv]
        steps = (f"; steps within the replicates' range (R_H {sph:.3f}, R_V {spv:.3f}): "
                 + (", ".join(small) if small else "none"))
    ours = "; ".join(f"W={100 * w:.0f} cm: R_H {a:.3f}, R_V {b:.3f}, Delta_HV {c:.3f}"
                     for w, a, b, c in zip(ws, RH, RV, D))
    return Verdict(ours + f"; Delta_HV peaks at {100 * ws[k]:.0f} cm; {note} (of Delta_HV){steps}", ok,
                   effect if effect is not None else math.nan, sp if sp is not None else math.nan, 0.0, effect, sp,
                   uncertainty="qualitative: the peak's margin against the replicates' spread of Delta_HV")


def c11(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    S0, S3, S4 = (settlement(r, ev.t) for r in (dry, mid, top))
    if not (S0 > 0 and S3 > 0):
        raise Missing("a lower water level has no settlement at the horizon")
    a, b = S4 / S0 - 1, S4 / S3 - 1
    sp, note = ev.spread(settlement)
    ba, bb = (change(v, sp, note, ev.disc, "max_settlement") for v in (a, b))
    ok = ba.contains(PAPER_C11[0]) and bb.contains(PAPER_C11[1]) and a > 0 and b > 0
    return Verdict(f"S(GWL {top.gwl:g} m) = {S4:.3g} m vs GWL {dry.gwl:g} m: {pct(a)}, vs GWL {mid.gwl:g} m: "
                   f"{pct(b)}; {note}", ok, a, ba.u, PAPER_C11[0], min(a, b, key=abs), sp, _signed([ba, bb], note),
                   f"vs GWL {dry.gwl:g} m {ba.text(100, '%', sign=True)}; vs GWL {mid.gwl:g} m {bb.text(100, '%', sign=True)}",
                   0.271 <= a <= 0.813 and 0.084 <= b <= 0.252)


def c12(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    rule = ev.peak_rule
    vals = [(peak_surge(r, ev.t, rule), peak_at(r, ev.t, rule)) for r in (top, mid, dry)]
    decline = all(f < s for s, f in vals)
    surges = [s for s, _ in vals]
    drops = [s - f for s, f in vals]
    order = surges[0] > surges[1] > surges[2] and drops[0] > drops[1] > drops[2]
    sp_s, note = ev.spread(lambda r, t: peak_surge(r, t, rule))
    sp_f, _ = ev.spread(lambda r, t: peak_at(r, t, rule))
    bands = [(single(s, sp_s, note, ev.disc, "peak_szz"), single(f, sp_f, note, ev.disc, "peak_szz"))
             for s, f in vals[1:]]
    within = all(bs.contains(ps) and bf.contains(pf) for (bs, bf), (ps, pf) in zip(bands, PAPER_C12[1:]))
    legacy = decline and order and all(abs(s / ps - 1) <= 0.20 and abs(f / pf - 1) <= 0.20
                                       for (s, f), (ps, pf) in zip(vals, PAPER_C12))
    effect = (drops[1] - drops[2]) / drops[1] if drops[1] else None
    sp, _ = ev.spread(lambda r, t: peak_surge(r, t, rule) - peak_at(r, t, rule))
    ours = "; ".join(f"GWL {r.gwl:g} m: {kpa(s)} -> {kpa(f)}" for r, (s, f) in zip((top, mid, dry), vals))
    ours += (f"; peak: {rule}; {'each declines' if decline else 'not each declines'}; surges and falls "
             f"{'ordered' if order else 'not ordered'} by GWL; the GWL {top.gwl:g} m fall fixes the calibrated horizon "
             f"(its anchor line), so only the GWL {mid.gwl:g} and {dry.gwl:g} m values are judged against the paper")
    unc = "; ".join(f"GWL {r.gwl:g} m {bs.text(1e-3, 'kPa')} -> {bf.value / 1e3:.1f} +- "
                    + (f"{bf.u / 1e3:.1f}" if bf.measured else "?") + " kPa"
                    for r, (bs, bf) in zip((mid, dry), bands))
    return Verdict(ours, decline and order and within, vals[1][1], bands[0][1].u, PAPER_C12[1][1], effect, sp,
                   "" if bands[0][0].measured else f"the peak's replicate spread: {note}", unc, legacy)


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
    rising = monotone([retention(r, ev.t)[3] for r in runs], False)
    out = []
    for idx, name in ((2, "R_V"), (1, "R_H"), (3, "delta_HV")):
        sp, note = ev.spread(lambda r, t, idx=idx: retention(r, t)[idx])
        out.append((sp, note))
    bands = [change(v, sp, note, ev.disc, q) for v, (sp, note), q in zip((rv, rh, dd), out, ("R_V", "R_H", "delta_HV"))]
    signs = rv < 0 and rh < 0 and dd > 0
    ok = all(b.contains(p) for b, p in zip(bands, PAPER_C13)) and rising and signs
    legacy = (-0.096 <= rv <= -0.032 and -0.165 <= rh <= -0.055 and 0.191 <= dd <= 0.573 and rising)
    unc = "; ".join(f"{n} {b.text(100, '%', sign=True)}" for n, b in zip(("R_V", "R_H", "Delta_HV"), bands))
    return Verdict(f"GWL {top.gwl:g} vs {dry.gwl:g} m (whole domain): R_V {pct(rv)}, R_H {pct(rh)}, Delta_HV "
                   f"{pct(dd)}; Delta_HV {'rises' if rising else 'does not rise'} monotonically with GWL; "
                   f"{out[1][1]} (of R_H)", ok, rh, bands[1].u, PAPER_C13[1], rh, out[1][0],
                   _signed(bands, out[1][1]), unc, legacy)
