"""The W and GWL series: C7-C10 (openings 13, 15, 17 cm at GWL 4 m) and C11-C13 (water
levels 0, 3, 4 m at the 15 cm opening).

Every case runs on the same packings (bed seeds), so a change between two cases is read
packing by packing, r_k = a_k / b_k - 1, and judged on its paired ensemble
(:mod:`.ensemble`): the paper's single realisation inside our 90 % prediction interval of
one paired change, and our 90 % confidence interval of the mean change excluding zero with
the paper's sign. A qualitative claim is read on each packing and judged on the fraction
that holds it. The peak stress is read under the evaluation's peak rule (horizon.PEAK_RULES:
the paper's peak above the pipe by default)."""
from __future__ import annotations

import math

import numpy as np

from ..horizon import smoothing_window
from ..study import Missing
from .uncertainty import case_label
from .core import (Evaluation, change_stats, combine, fraction_stats, judged, kpa, merge_stats, monotone, pct,
                   peak_at, peak_surge, retention, settlement, value_stats)
from .ensemble import NOT_MEASURABLE, NOT_REPRODUCED, REPRODUCED, Interval, Judgement, judge_fraction, \
    judge_trend, judge_value, widen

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


# A change's discretisation error is its own (the ladder's rungs run on the pairs); until
# the ladder has run a pair it is unmeasured, not borrowed from the baseline's absolute error
# (a bias both cases share cancels in their ratio).
def _change_disc(ev: Evaluation, quantity: str, a, b) -> float | None:
    return ev.disc.change(quantity, case_label(a.W, a.gwl), case_label(b.W, b.gwl))


def _pct_iv(iv) -> str:
    return f"[{100 * iv[0]:+.1f}, {100 * iv[1]:+.1f}] %"


def _trend_line(name: str, pc, j: Judgement) -> str:
    m = pc.change.mean
    return (f"{name}: mean {pct(m)} over {pc.change.n} packings, CI90 {_pct_iv(j.ci) if j.ci else '-'}, "
            f"PI90 {_pct_iv(j.interval)}")


def c7(ev: Evaluation):
    runs = _two_W(ev.study)
    lo, hi = runs[0], runs[-1]
    pc = ev.paired(settlement, hi, lo)
    j = judge_trend(pc, PAPER_C7, _change_disc(ev, "max_settlement", hi, lo))
    s_lo, s_hi = ev.values(settlement, lo), ev.values(settlement, hi)
    ours = (f"S(W={100 * hi.W:.0f} cm) = {s_hi.mean:.3g} m, S(W={100 * lo.W:.0f} cm) = {s_lo.mean:.3g} m (means); "
            + _trend_line("paired change", pc, j))
    return judged(ours, j, change_stats(pc, j), pc.change.mean, j.interval.half, PAPER_C7)


def _level_time(t, y, level):
    k = np.nonzero(y >= level)[0]
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def _lead(runs, t_h):
    """``(times, rates, level)`` of one packing's openings: when the peak vertical
    displacement first reaches half the smallest maximum, and the largest rate of its
    moving average."""
    level = 0.5 * min(float(np.nanmax(r.until("peak_disp", t_h)[1])) for r in runs)
    times, rates = [], []
    for r in runs:
        t, y = r.until("peak_disp", t_h)
        times.append(_level_time(t, y, level) if level > 0 else math.nan)
        if t.size < 2:
            rates.append(math.nan)
            continue
        k = max(1, int(round(r.smoothing_window() / max(float(np.median(np.diff(t))), 1e-12))))
        k = min(k, t.size)  # a window no longer than the series (np.convolve 'same' would grow it)
        ys = np.convolve(y, np.ones(k) / k, mode="same")
        rates.append(float(np.nanmax(np.gradient(ys, t))))
    return times, rates, level


def c8(ev: Evaluation):
    runs = _two_W(ev.study)
    holds = lambda rs: (lambda tr: monotone(tr[0], True) and monotone(tr[1], False))(_lead(rs, ev.t))
    k, n, left = ev.per_packing(runs, holds)
    j = judge_fraction(k, n)
    times, rates, level = _lead(runs, ev.t)
    ours = (f"first packing: " + "; ".join(f"W={100 * r.W:.0f} cm: t({level:.3g} m) = {ti:.3g} s, max rate {ra:.3g} m/s"
                                          for r, ti, ra in zip(runs, times, rates))
            + f"; earlier and faster with W on {k} of {n} packings")
    return judged(ours, j, fraction_stats(k, n, left, j), k / n if n else math.nan, math.nan, 0.5)


def c9(ev: Evaluation):
    runs = _two_W(ev.study)
    rule = ev.peak_rule
    b = ev.study.baseline()
    surge_ = lambda r, t: peak_surge(r, t, rule)
    final_ = lambda r, t: peak_at(r, t, rule)
    # "Varies little": the largest and smallest openings' surges differ by less than one
    # realisation of the baseline scatters (its prediction interval about its mean, relative).
    pc = ev.paired(surge_, runs[-1], runs[0])
    eb = ev.values(surge_, b)
    # The change's own discretisation error (the change ladder), on r = a / b - 1 as |1 + r| x it.
    e_s = _change_disc(ev, "peak_surge", runs[-1], runs[0])
    ci = pc.change.ci()
    if ci.measured and e_s is not None:
        ci = widen(ci, absolute=e_s * abs(1.0 + pc.change.mean)).interval
    noise = eb.pi().half / abs(eb.mean) if eb.n >= 2 and eb.mean else math.nan
    if not (ci.measured and math.isfinite(noise)):
        j_s = Judgement(NOT_MEASURABLE, f"surge change or the baseline's scatter unmeasured ({pc.change.note()})")
    elif -noise <= ci.lo and ci.hi <= noise:
        j_s = Judgement(REPRODUCED, f"the surge change's CI90 {_pct_iv(ci)} lies within one realisation's scatter "
                                    f"+-{100 * noise:.1f} %", None, pc.change.mean, Interval(-noise, noise))
    elif ci.lo > noise or ci.hi < -noise:
        j_s = Judgement(NOT_REPRODUCED, f"the surge change's CI90 {_pct_iv(ci)} lies beyond one realisation's "
                                        f"scatter +-{100 * noise:.1f} %", None, pc.change.mean, Interval(-noise, noise))
    else:
        j_s = Judgement(NOT_MEASURABLE, f"the surge change's CI90 {_pct_iv(ci)} straddles one realisation's scatter "
                                        f"+-{100 * noise:.1f} %", None, pc.change.mean, Interval(-noise, noise))
    k, n, left = ev.per_packing(runs, lambda rs: monotone([final_(r, ev.t) for r in rs], True))
    j_f = judge_fraction(k, n)
    j = combine([j_s, j_f])
    means = [(ev.values(surge_, r).mean, ev.values(final_, r).mean) for r in runs]
    ours = ("; ".join(f"W={100 * r.W:.0f} cm: surge {kpa(s)}, at the horizon {kpa(f)} (means)"
                      for r, (s, f) in zip(runs, means))
            + f"; peak: {rule}; surge, largest vs smallest opening: {j_s.reason}; the later peak falls with W on "
              f"{k} of {n} packings")
    stats = merge_stats(change_stats(pc, Judgement(j_s.verdict, "", ci=ci, interval=Interval(math.nan, math.nan)),
                                     "surge"), fraction_stats(k, n, left, j_f, "later peak falling"))
    return judged(ours, j, stats, pc.change.mean, noise, 0.0)


def c10(ev: Evaluation):
    runs = _two_W(ev.study)
    if len(runs) < 3:
        raise Missing(f"a peak of Delta_HV needs at least three openings; found {len(runs)}")
    ws = [r.W for r in runs]
    target = int(np.argmin([abs(w - 0.15) for w in ws]))
    interior = 0 < target < len(ws) - 1

    def holds(rs):
        fab = [retention(r, ev.t) for r in rs]
        RH, RV, D = [f[1] for f in fab], [f[2] for f in fab], [f[3] for f in fab]
        return monotone(RH) and monotone(RV) and int(np.argmax(D)) == target and interior

    k, n, left = ev.per_packing(runs, holds)
    j = judge_fraction(k, n)
    means = [[ev.values(lambda r, t, i=i: retention(r, t)[i], run).mean for i in (1, 2, 3)] for run in runs]
    ours = ("; ".join(f"W={100 * w:.0f} cm: R_H {a:.3f}, R_V {b:.3f}, Delta_HV {c:.3f} (means)"
                      for w, (a, b, c) in zip(ws, means))
            + f"; R_H and R_V falling with W and Delta_HV largest at {100 * ws[target]:.0f} cm on {k} of {n} packings")
    return judged(ours, j, fraction_stats(k, n, left, j), k / n if n else math.nan, math.nan, 0.5)


def c11(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    parts, stats, lines = [], [], []
    for other, paper in ((dry, PAPER_C11[0]), (mid, PAPER_C11[1])):
        pc = ev.paired(settlement, top, other)
        j = judge_trend(pc, paper, _change_disc(ev, "max_settlement", top, other))
        parts.append(j)
        stats.append(change_stats(pc, j, f"vs GWL {other.gwl:g} m"))
        lines.append(_trend_line(f"S(GWL {top.gwl:g} m) vs GWL {other.gwl:g} m", pc, j))
    j = combine(parts)
    return judged("; ".join(lines), j, merge_stats(*stats), parts[0].estimate, parts[0].interval.half, PAPER_C11[0])


def c12(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    rule = ev.peak_rule
    surge_ = lambda r, t: peak_surge(r, t, rule)
    final_ = lambda r, t: peak_at(r, t, rule)

    def ordered(rs):
        vals = [(surge_(r, ev.t), final_(r, ev.t)) for r in rs]   # top, mid, dry
        surges, drops = [s for s, _ in vals], [s - f for s, f in vals]
        return (all(f < s for s, f in vals) and surges[0] > surges[1] > surges[2]
                and drops[0] > drops[1] > drops[2])

    k, n, left = ev.per_packing([top, mid, dry], ordered)
    parts = [judge_fraction(k, n)]
    stats = [fraction_stats(k, n, left, parts[0], "declining, ordered by GWL")]
    # A case's value at scale 1 is the baseline's times the case's ratio to it: the baseline's
    # error (the ladder) and the ratio's (the change ladder) in quadrature; the ratio's alone
    # is unmeasured without a change ladder, and the baseline's stands.
    base_disc = ev.disc.get("peak_szz")
    lines = []
    for r, (ps, pf) in zip((mid, dry), PAPER_C12[1:]):
        for name, q, paper, ratio_q in (("surge", surge_, ps, "peak_surge"), ("later", final_, pf, "peak_szz")):
            ens = ev.values(q, r)
            e_ratio = _change_disc(ev, ratio_q, r, top)
            disc = base_disc if e_ratio is None or base_disc is None else math.hypot(base_disc, e_ratio)
            jv = judge_value(ens, paper, disc)
            parts.append(jv)
            stats.append(value_stats(ens, jv, 1e-3, "kPa", 1, f"GWL {r.gwl:g} m {name}"))
            lines.append(f"GWL {r.gwl:g} m {name} {kpa(ens.mean)} (paper {kpa(paper)}: "
                         f"{'inside' if jv.verdict == REPRODUCED else 'outside' if jv.verdict == NOT_REPRODUCED else 'undecided'})")
    j = combine(parts)
    top_means = (ev.values(surge_, top).mean, ev.values(final_, top).mean)
    ours = (f"GWL {top.gwl:g} m: {kpa(top_means[0])} -> {kpa(top_means[1])} (means; its fall fixes the calibrated "
            f"horizon, the anchor line); " + "; ".join(lines) + f"; peak: {rule}; each declines and surges and falls "
            f"ordered by GWL on {k} of {n} packings")
    return judged(ours, j, merge_stats(*stats), ev.values(final_, mid).mean, math.nan, PAPER_C12[1][1],
                  uncertainty="the paper's GWL 3 and 0 m values against our 90 % prediction intervals (with the "
                              "baseline's " + ev.disc.note("peak_szz") + ", and each ratio to the baseline's "
                              + ("from the change ladder" if ev.disc.change("peak_szz", case_label(mid.W, mid.gwl),
                                                                            case_label(top.W, top.gwl)) is not None
                                 else "unmeasured") + "); the ordering per packing")


def c13(ev: Evaluation):
    dry, mid, top = _gwl_triplet(ev.study)
    runs = ev.study.gwl_series()
    parts, stats, lines = [], [], []
    for idx, name, q, paper in ((2, "R_V", "R_V", PAPER_C13[0]), (1, "R_H", "R_H", PAPER_C13[1]),
                                (3, "Delta_HV", "delta_HV", PAPER_C13[2])):
        pc = ev.paired(lambda r, t, idx=idx: retention(r, t)[idx], top, dry)
        j = judge_trend(pc, paper, _change_disc(ev, q, top, dry))
        parts.append(j)
        stats.append(change_stats(pc, j, name))
        lines.append(_trend_line(name, pc, j))
    k, n, left = ev.per_packing(runs, lambda rs: monotone([retention(r, ev.t)[3] for r in rs], False))
    jr = judge_fraction(k, n)
    parts.append(jr)
    stats.append(fraction_stats(k, n, left, jr, "Delta_HV rising with GWL"))
    j = combine(parts)
    ours = (f"GWL {top.gwl:g} vs {dry.gwl:g} m (whole domain): " + "; ".join(lines)
            + f"; Delta_HV rises monotonically with GWL on {k} of {n} packings")
    return judged(ours, j, merge_stats(*stats), parts[1].estimate, parts[1].interval.half, PAPER_C13[1])
