"""Verdicts from an ensemble of packings (leakdem.report.claims.ensemble): the intervals
against scipy, pairing, the discretisation term, and each criterion on synthetic ensembles
that must pass, fail, or stay undecided until the stated number of packings decides.

Tolerances: intervals against scipy / an independent formula to 1e-12 (absolute and
relative); synthetic means and sds are exact by standardising, so the criteria's
decisions are compared exactly."""
import math
import statistics

import numpy as np
import pytest
from scipy import stats

from leakdem.report.claims.core import VERDICTS
from leakdem.report.claims.ensemble import (NOT_MEASURABLE, NOT_REPRODUCED, PACKINGS_CAP, REPRODUCED, Ensemble,
                                            Interval, PairedChange, clopper_pearson, fmt_interval, judge_fraction,
                                            judge_trend, judge_value, paired_change, widen)

TOL = dict(rel=1e-12, abs=1e-12)


def sample(n, mean, sd, seed=0):
    """n normal draws standardised to exactly ``mean`` and ``sd`` (ddof=1)."""
    x = np.random.default_rng(seed).standard_normal(n)
    return Ensemble((x - x.mean()) / x.std(ddof=1) * sd + mean)


def test_the_verdicts_are_the_claims_tables():
    assert {REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE} <= set(VERDICTS)


# ---- intervals ---------------------------------------------------------------------
@pytest.mark.parametrize("level", [0.90, 0.95])
def test_ci_and_pi_against_scipy_on_a_known_sample(level):
    vals = [1.0, 2.5, 3.1, 4.7, 2.2]
    e = Ensemble(vals + [math.nan, math.inf])
    assert (e.n, e.n_jammed) == (5, 2)
    m, s = statistics.fmean(vals), statistics.stdev(vals)
    assert e.mean == pytest.approx(m, **TOL) and e.sd == pytest.approx(s, **TOL)
    lo, hi = stats.t.interval(level, df=4, loc=m, scale=s / math.sqrt(5))
    assert e.ci(level) == (pytest.approx(lo, **TOL), pytest.approx(hi, **TOL))
    h = stats.t.ppf((1 + level) / 2, 4) * s * math.sqrt(1 + 1 / 5)
    assert e.pi(level) == (pytest.approx(m - h, **TOL), pytest.approx(m + h, **TOL))


def test_ci_and_pi_on_a_larger_sample():
    x = np.random.default_rng(7).normal(3.0, 0.4, 40)
    e = Ensemble(x)
    lo, hi = stats.t.interval(0.9, df=39, loc=x.mean(), scale=stats.sem(x))
    assert e.ci() == (pytest.approx(lo, **TOL), pytest.approx(hi, **TOL))
    h = stats.t.ppf(0.95, 39) * np.std(x, ddof=1) * math.sqrt(1 + 1 / 40)
    assert e.pi().half == pytest.approx(h, **TOL) and e.pi().centre == pytest.approx(x.mean(), **TOL)
    assert e.pi().half > e.ci().half * math.sqrt(40)      # a draw spreads more than the mean


def test_fewer_than_two_packings_give_no_interval_and_no_verdict():
    for vals in ([], [math.nan, math.nan], [math.nan, 3.0]):
        e = Ensemble(vals)
        assert e.n < 2 and math.isnan(e.sd)
        assert all(math.isnan(b) for b in (*e.ci(), *e.pi()))
        v = judge_value(e, 3.0)
        # a prediction interval exists from two packings on, and it always decides
        assert v.verdict == NOT_MEASURABLE and v.packings_to_decide == 2
        t = judge_trend(e, 0.3)
        assert t.verdict == NOT_MEASURABLE and t.packings_to_decide is None
    assert math.isnan(Ensemble([]).mean) and Ensemble([math.nan, 3.0]).mean == 3.0
    for seed in range(5):
        assert judge_value(sample(2, 3.0, 1.0, seed), 3.5).verdict != NOT_MEASURABLE
    assert judge_fraction(0, 0).verdict == NOT_MEASURABLE and judge_fraction(0, 0).packings_to_decide is None


# ---- pairing -----------------------------------------------------------------------
def test_pairing_cancels_the_spread_both_cases_share():
    rng = np.random.default_rng(3)
    n = 20
    b = 100.0 * (1.0 + 0.3 * rng.standard_normal(n))           # 30 % packing-to-packing spread
    a = 1.3 * b * (1.0 + 0.005 * rng.standard_normal(n))       # the same packings, +30 %, 0.5 % noise
    pc = paired_change(a, b)
    assert pc.n_left_out == 0 and pc.change.n == n
    assert pc.change.mean == pytest.approx(0.3, abs=0.01)
    assert pc.correlation > 0.99
    # the first-order SE of mean(a)/mean(b) from independent draws, computed here again
    R = a.mean() / b.mean()
    se_u = math.sqrt(np.var(a, ddof=1) / n + R ** 2 * np.var(b, ddof=1) / n) / b.mean()
    assert pc.unpaired_se == pytest.approx(se_u, **TOL)
    assert pc.paired_se == pytest.approx(np.std(a / b - 1, ddof=1) / math.sqrt(n), **TOL)
    assert pc.pairing_gain == pytest.approx(se_u / pc.paired_se, **TOL)
    # the paired CI at least 10x narrower than an unpaired one with the same t factor
    unpaired_half = stats.t.ppf(0.95, n - 1) * se_u
    assert pc.change.ci().half < 0.1 * unpaired_half
    # a PairedChange is judged directly: a value inside its PI (+-1.2 %) reproduces
    assert judge_trend(pc, pc.change.mean + 0.5 * pc.change.pi().half).verdict == REPRODUCED


def test_jammed_packings_are_left_out_of_the_pairs_and_counted():
    rng = np.random.default_rng(5)
    b = 50.0 + 5.0 * rng.standard_normal(12)
    a = 1.1 * b
    a[3] = math.nan                  # jammed in case a only
    b[7] = math.nan                  # in case b only
    a[10] = b[10] = math.nan         # in both
    pc = paired_change(Ensemble(a), Ensemble(b))
    assert pc.n_left_out == 3 and pc.change.n == 9 and pc.change.n_jammed == 3
    assert np.isnan(pc.change.values[[3, 7, 10]]).all()
    ok = np.isfinite(a) & np.isfinite(b)
    assert pc.change.values[ok] == pytest.approx(a[ok] / b[ok] - 1, **TOL)
    assert "3 left out (jammed, or ended before the reading)" in pc.change.note()
    with pytest.raises(ValueError):
        paired_change(a, b[:-1])


def test_correlation_is_nan_with_fewer_than_three_pairs_or_no_variance():
    assert math.isnan(paired_change([1.0, 2.0], [1.0, 2.0]).correlation)
    assert math.isnan(paired_change([1.0, 2.0, 3.0], [2.0, 2.0, 2.0]).correlation)
    assert math.isnan(paired_change([1.0, math.nan], [1.0, 2.0]).paired_se)


# ---- the discretisation term -------------------------------------------------------
def test_widen_adds_the_discretisation_in_quadrature():
    w = widen(Interval(8.0, 12.0), 0.05)                  # 5 % of the centre, 10: 0.5
    assert w.measured and w.systematic == pytest.approx(0.5, **TOL)
    assert w.interval.centre == pytest.approx(10.0, **TOL)
    assert w.interval.half == pytest.approx(math.hypot(2.0, 0.5), **TOL)
    assert widen((8.0, 12.0), absolute=0.5).interval == w.interval
    assert widen((8.0, 12.0), 0.1, about=5.0).systematic == pytest.approx(0.5, **TOL)
    u = widen((8.0, 12.0), None)
    assert not u.measured and u.interval == (8.0, 12.0) and u.note() == "discretisation unmeasured"
    with pytest.raises(ValueError):
        widen((8.0, 12.0), 0.1, absolute=0.1)


def test_a_paper_value_just_outside_the_pi_comes_inside_with_a_discretisation_error():
    e = sample(20, 10.0, 1.0)
    paper = e.pi().hi + 0.01
    bare = judge_value(e, paper)
    assert bare.verdict == NOT_REPRODUCED and "discretisation unmeasured" in bare.reason
    wide = judge_value(e, paper, disc=0.05)               # 0.5 on a mean of 10
    assert wide.verdict == REPRODUCED
    assert wide.interval.half == pytest.approx(math.hypot(e.pi().half, 0.5), **TOL)
    assert judge_value(e, paper, disc_abs=0.5).verdict == REPRODUCED


# ---- a value the paper reports once -----------------------------------------------
def test_judge_value_passes_and_fails():
    e = sample(20, 10.0, 1.0)                              # PI 10 +- 1.77
    ok = judge_value(e, 11.0)
    assert ok.verdict == REPRODUCED and ok.packings_to_decide is None and "inside" in ok.reason
    assert ok.estimate == pytest.approx(10.0, **TOL)
    bad = judge_value(e, 14.0)
    assert bad.verdict == NOT_REPRODUCED and bad.packings_to_decide is None and "outside" in bad.reason
    # the PI, not the CI: the paper's one run lies outside our mean's CI and still reproduces
    assert not e.ci().contains(11.0)


# ---- a signed change ----------------------------------------------------------------
def test_judge_trend_reproduces_a_signed_change_inside_the_pi():
    t = judge_trend(sample(20, 0.30, 0.05), 0.32)
    assert t.verdict == REPRODUCED and t.packings_to_decide is None
    assert t.ci.lo > 0 and t.interval.contains(0.32)


def test_judge_trend_fails_outside_the_pi():
    t = judge_trend(sample(20, 0.30, 0.05), 0.60)
    assert t.verdict == NOT_REPRODUCED and "outside our prediction interval" in t.reason


def test_judge_trend_fails_on_the_opposite_sign():
    e = sample(30, -0.05, 0.10)                            # CI excludes zero below, PI holds +0.05
    assert e.pi().contains(0.05) and e.ci().hi < 0
    t = judge_trend(e, 0.05)
    assert t.verdict == NOT_REPRODUCED and "opposite sign" in t.reason


def test_judge_trend_fails_on_no_effect():
    e = sample(40, 0.0, 0.10)                              # CI +-0.027 about 0, PI holds +0.10
    assert e.pi().contains(0.10) and e.ci().contains(0.0) and not e.ci().contains(0.10)
    t = judge_trend(e, 0.10)
    assert t.verdict == NOT_REPRODUCED and "no effect" in t.reason


def test_an_undecided_trend_is_decided_by_the_packings_it_names():
    e = sample(5, 0.05, 0.20)
    t = judge_trend(e, 0.10)
    assert t.verdict == NOT_MEASURABLE
    k = t.packings_to_decide
    assert k is not None and 5 < k <= PACKINGS_CAP and f"{k} packings would decide" in t.reason
    # the brief's rule: the CI half-width below |mean| or below |paper - mean|
    half = lambda n: stats.t.ppf(0.95, n - 1) * 0.20 / math.sqrt(n)
    assert half(k) < 0.05 <= half(k - 1)
    assert judge_trend(sample(k, 0.05, 0.20, seed=11), 0.10).verdict != NOT_MEASURABLE
    assert judge_trend(sample(k - 1, 0.05, 0.20, seed=11), 0.10).verdict == NOT_MEASURABLE


def test_a_trend_beyond_the_cap_or_limited_by_discretisation_says_so():
    t = judge_trend(sample(5, 0.001, 0.2), 0.002)
    assert t.verdict == NOT_MEASURABLE and t.packings_to_decide is None
    assert f"more than {PACKINGS_CAP}" in t.reason
    d = judge_trend(sample(5, 0.01, 0.05), 0.02, disc=0.05)   # 5 % of 1.01 exceeds both 0.01 gaps
    assert d.verdict == NOT_MEASURABLE and d.packings_to_decide is None
    assert "discretisation error limits" in d.reason
    with pytest.raises(ValueError):
        judge_trend(sample(5, 0.1, 0.1), 0.0)


def test_a_change_is_widened_by_the_discretisation_of_its_quantity():
    e = sample(20, 0.30, 0.05)
    t = judge_trend(e, 0.32, disc=0.04)                       # on r: |1 + 0.30| x 4 %
    assert t.interval.half == pytest.approx(math.hypot(e.pi().half, 1.3 * 0.04), **TOL)
    assert t.ci.half == pytest.approx(math.hypot(e.ci().half, 1.3 * 0.04), **TOL)


# ---- a qualitative claim read per packing ------------------------------------------
def test_clopper_pearson_against_scipy():
    for k, n in [(0, 10), (3, 10), (10, 10), (7, 20), (1, 1)]:
        ref = stats.binomtest(k, n).proportion_ci(confidence_level=0.9, method="exact")
        assert clopper_pearson(k, n) == (pytest.approx(ref.low, **TOL), pytest.approx(ref.high, **TOL))


def test_judge_fraction_passes_fails_and_waits():
    ok = judge_fraction(18, 20)
    assert ok.verdict == REPRODUCED and ok.interval.lo > 0.5 and ok.packings_to_decide is None
    bad = judge_fraction(2, 20)
    assert bad.verdict == NOT_REPRODUCED and bad.interval.hi < 0.5
    assert judge_fraction(2, 20, claim_holds_if="minority").verdict == REPRODUCED
    assert judge_fraction(18, 20, claim_holds_if="minority").verdict == NOT_REPRODUCED
    wait = judge_fraction(6, 10)
    assert wait.verdict == NOT_MEASURABLE
    k = wait.packings_to_decide
    assert k is not None and 10 < k <= PACKINGS_CAP
    # draw k packings with the same fraction (0.6 k is never a half-integer): decided
    hits = np.zeros(k, bool)
    hits[:round(0.6 * k)] = True
    np.random.default_rng(2).shuffle(hits)
    assert judge_fraction(int(hits.sum()), k).verdict == REPRODUCED
    assert judge_fraction(round(0.6 * (k - 1)), k - 1).verdict == NOT_MEASURABLE
    # the same, read off scipy's exact interval: its lower bound crosses 1/2 at k
    cp = lambda n: stats.binomtest(round(0.6 * n), n).proportion_ci(confidence_level=0.9, method="exact")
    assert cp(k).low > 0.5 >= cp(k - 1).low
    half = judge_fraction(5, 10)
    assert half.verdict == NOT_MEASURABLE and half.packings_to_decide is None and "exactly 1/2" in half.reason
    with pytest.raises(ValueError):
        judge_fraction(11, 10)
    with pytest.raises(ValueError):
        judge_fraction(5, 10, claim_holds_if="most")


def test_fmt_interval():
    assert fmt_interval(0.123, 0.456) == "[+12.3, +45.6] %"
    assert fmt_interval(math.nan, 2.0, scale=1, unit="kPa", sign=False) == "[?, 2.0] kPa"
