"""Verdicts from an ensemble of packings: the statistics that replace the fixed bands of
:mod:`.uncertainty` (range over mean of three replicates, sqrt(2) for a change).

Every case of the study runs on the same N bed packings (seeds 1..N). A packing whose
opening jammed gives NaN for that case; it is left out of the statistics and counted.

* One case's quantity is an :class:`Ensemble`. The paper reports one realisation of its
  model, so its value is held against our **prediction interval** of one new realisation,
  not the confidence interval of our mean (which shrinks to nothing as N grows).
* A change between two cases is taken **per packing** (:func:`paired_change`): the
  packing-to-packing spread both cases share cancels in a_k / b_k, which treating the cases
  as independent draws would count twice.
* A discretisation error (a bias of the particle size, not noise: it does not shrink with
  N) is added to an interval's half width in quadrature (:func:`widen`); when it is
  unmeasured the interval is left as it is and the result says so.
* A verdict that cannot be given yet says how many packings would give it, with the
  observed mean and sd held fixed (``packings_to_decide``).

Levels are two-sided: 0.90 puts 5 % in each tail.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import stats

__all__ = ["REPRODUCED", "NOT_REPRODUCED", "NOT_MEASURABLE", "LEVEL", "PACKINGS_CAP", "Interval", "Ensemble",
           "PairedChange", "paired_change", "Widened", "widen", "Judgement", "judge_value", "judge_trend",
           "judge_fraction", "clopper_pearson", "fmt_interval"]

# The verdicts of core.VERDICTS a criterion here can give (not imported: this module is
# numpy/scipy only).
REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE = "reproduced", "not reproduced", "not measurable"
LEVEL = 0.90
# The largest ensemble packings_to_decide searches; beyond it the answer is "more than".
PACKINGS_CAP = 200

_NAN = math.nan


class Interval(NamedTuple):
    """A closed interval [lo, hi]; (NaN, NaN) when it cannot be measured."""

    lo: float
    hi: float

    @property
    def centre(self) -> float:
        return 0.5 * (self.lo + self.hi)

    @property
    def half(self) -> float:
        return 0.5 * (self.hi - self.lo)

    @property
    def measured(self) -> bool:
        return math.isfinite(self.lo) and math.isfinite(self.hi)

    def contains(self, x: float) -> bool:
        return self.measured and self.lo <= x <= self.hi


_NO_INTERVAL = Interval(_NAN, _NAN)


def _t(level: float, n: int) -> float:
    """The two-sided Student-t factor t_{(1+level)/2, n-1}."""
    return float(stats.t.ppf(0.5 * (1.0 + level), n - 1))


def _halves(sd: float, n: int, level: float) -> tuple[float, float]:
    """Half widths of the CI of the mean and of the prediction interval of one new draw."""
    t = _t(level, n)
    return t * sd / math.sqrt(n), t * sd * math.sqrt(1.0 + 1.0 / n)


@dataclass(frozen=True, eq=False)
class Ensemble:
    """One quantity of one case, per packing (index k: seed k + 1); NaN where the packing
    jammed or the value is missing."""

    values: np.ndarray
    label: str = ""

    def __post_init__(self):
        object.__setattr__(self, "values", np.asarray(self.values, float).ravel())

    @property
    def finite(self) -> np.ndarray:
        return self.values[np.isfinite(self.values)]

    @property
    def n(self) -> int:
        return int(np.isfinite(self.values).sum())

    @property
    def n_jammed(self) -> int:
        """Packings left out (jammed, missing or non-finite)."""
        return self.values.size - self.n

    @property
    def mean(self) -> float:
        return float(self.finite.mean()) if self.n else _NAN

    @property
    def sd(self) -> float:
        return float(self.finite.std(ddof=1)) if self.n >= 2 else _NAN

    def ci(self, level: float = LEVEL) -> Interval:
        """Student-t confidence interval of the mean."""
        if self.n < 2:
            return _NO_INTERVAL
        h = _halves(self.sd, self.n, level)[0]
        return Interval(self.mean - h, self.mean + h)

    def pi(self, level: float = LEVEL) -> Interval:
        """Prediction interval of one new realisation: mean +- t sd sqrt(1 + 1/n) (the
        paper's one run is such a realisation of its model)."""
        if self.n < 2:
            return _NO_INTERVAL
        h = _halves(self.sd, self.n, level)[1]
        return Interval(self.mean - h, self.mean + h)

    def note(self) -> str:
        j = f", {self.n_jammed} left out (jammed, or ended before the reading)" if self.n_jammed else ""
        return f"n = {self.n} of {self.values.size} packings{j}"


# ---- a change between two cases on the same packings ---------------------------------
@dataclass(frozen=True, eq=False)
class PairedChange:
    """r_k = a_k / b_k - 1 per packing, and what pairing buys."""

    change: Ensemble        # NaN where a pair was left out
    n_left_out: int         # pairs with a jammed (non-finite) member, or b_k = 0
    correlation: float      # Pearson r of (a_k, b_k); NaN with n < 3 or zero variance
    paired_se: float        # sd(r) / sqrt(n)
    unpaired_se: float      # the same change's SE were a and b independent draws

    @property
    def pairing_gain(self) -> float:
        """unpaired_se / paired_se: how much narrower pairing makes the change's CI."""
        if not (math.isfinite(self.paired_se) and math.isfinite(self.unpaired_se)):
            return _NAN
        return self.unpaired_se / self.paired_se if self.paired_se > 0 else math.inf


def paired_change(a: Ensemble | np.ndarray, b: Ensemble | np.ndarray) -> PairedChange:
    """The relative change of case ``a`` from case ``b``, packing by packing."""
    va = a.values if isinstance(a, Ensemble) else np.asarray(a, float).ravel()
    vb = b.values if isinstance(b, Ensemble) else np.asarray(b, float).ravel()
    if va.shape != vb.shape:
        raise ValueError(f"paired_change: the two cases must share their packings ({va.size} vs {vb.size})")
    ok = np.isfinite(va) & np.isfinite(vb) & (vb != 0)
    r = np.full(va.shape, _NAN)
    r[ok] = va[ok] / vb[ok] - 1.0
    x, y, n = va[ok], vb[ok], int(ok.sum())

    corr = _NAN
    if n >= 3 and x.std() > 0 and y.std() > 0:
        corr = float(np.corrcoef(x, y)[0, 1])

    paired = unpaired = _NAN
    if n >= 2:
        paired = float(r[ok].std(ddof=1) / math.sqrt(n))
        # First-order (delta-method) SE of mean(a)/mean(b) from independent samples of the
        # same pairs, so that pairing is the only difference:
        # sqrt(var a / n + R^2 var b / n) / mean b, R = mean a / mean b.
        mb = y.mean()
        if mb != 0:
            R = x.mean() / mb
            unpaired = float(math.sqrt(x.var(ddof=1) / n + R * R * y.var(ddof=1) / n) / abs(mb))
    return PairedChange(Ensemble(r), va.size - n, corr, paired, unpaired)


# ---- the discretisation error: a systematic term -------------------------------------
@dataclass(frozen=True)
class Widened:
    """An interval with a systematic error added in quadrature to its half width."""

    interval: Interval              # the widened one (the input itself when unmeasured)
    systematic: float | None        # the absolute term added; None: unmeasured

    @property
    def measured(self) -> bool:
        return self.systematic is not None

    def note(self) -> str:
        return "discretisation unmeasured" if self.systematic is None else \
            f"discretisation {self.systematic:.3g} in quadrature"


def widen(interval: Interval | tuple, rel: float | None = None, *, absolute: float | None = None,
          about: float | None = None) -> Widened:
    """Half width h -> sqrt(h^2 + e^2), the centre kept; ``e = absolute``, or ``rel`` x
    |``about``| (the value the relative error is of; the interval's centre by default)."""
    iv = Interval(*interval)
    if rel is not None and absolute is not None:
        raise ValueError("widen: give a relative or an absolute error, not both")
    if rel is None and absolute is None:
        return Widened(iv, None)
    e = abs(absolute) if absolute is not None else abs(rel) * abs(iv.centre if about is None else about)
    h = math.hypot(iv.half, e)
    return Widened(Interval(iv.centre - h, iv.centre + h), e)


# ---- criteria ------------------------------------------------------------------------
@dataclass(frozen=True)
class Judgement:
    """A criterion's answer. ``packings_to_decide`` (for "not measurable" only): the smallest
    ensemble that would decide with the observed mean and sd held fixed; None when the
    verdict is given, when more than PACKINGS_CAP would be needed, or when no number can
    decide (``reason`` says which)."""

    verdict: str
    reason: str
    packings_to_decide: int | None = None
    estimate: float = _NAN                  # our mean (value, change) or fraction
    interval: Interval = _NO_INTERVAL       # what the paper's value (or 1/2) was held against
    ci: Interval | None = None              # a trend's CI of the mean change, widened


def _systematic(rel, absolute, about) -> float | None:
    if rel is not None and absolute is not None:
        raise ValueError("give disc (relative) or disc_abs (absolute), not both")
    if absolute is not None:
        return abs(absolute)
    return None if rel is None else abs(rel) * abs(about)


def _g(x: float) -> str:
    return f"{x:.4g}"


def _search(decides, n_from: int) -> tuple[int | None, str]:
    """The smallest n in (n_from, PACKINGS_CAP] with decides(n), and its words."""
    for m in range(max(n_from + 1, 2), PACKINGS_CAP + 1):
        if decides(m):
            return m, f"{m} packings would decide"
    return None, f"more than {PACKINGS_CAP} packings would be needed"


def judge_value(ens: Ensemble, paper: float, disc: float | None = None, *, disc_abs: float | None = None,
                level: float = LEVEL) -> Judgement:
    """A quantity the paper reports once: reproduced when its value lies in our prediction
    interval of one realisation, widened by the discretisation error (``disc`` relative to
    our mean, or ``disc_abs``)."""
    if ens.n < 2:
        # No sd yet; two finite packings give a PI, and a PI test always decides.
        return Judgement(NOT_MEASURABLE, f"{ens.note()}: a prediction interval needs 2; 2 packings would decide",
                         2, ens.mean)
    w = widen(ens.pi(level), absolute=_systematic(disc, disc_abs, ens.mean))
    inside = w.interval.contains(paper)
    where = "inside" if inside else "outside"
    sys_note = w.note() if disc is None or not w.measured else \
        f"discretisation {100 * disc:.1f} % ({_g(w.systematic)}) in quadrature"
    reason = (f"paper {_g(paper)} {where} our {100 * level:.0f} % prediction interval "
              f"[{_g(w.interval.lo)}, {_g(w.interval.hi)}] ({ens.note()}; {sys_note})")
    return Judgement(REPRODUCED if inside else NOT_REPRODUCED, reason, None, ens.mean, w.interval)


def _trend(mean: float, sd: float, n: int, paper: float, e: float, level: float) -> tuple[str, str, Interval,
                                                                                          Interval]:
    """The trend rule on summary statistics (also used to find packings_to_decide)."""
    hc, hp = _halves(sd, n, level)
    hc, hp = math.hypot(hc, e), math.hypot(hp, e)
    ci, pi = Interval(mean - hc, mean + hc), Interval(mean - hp, mean + hp)
    if not pi.contains(paper):
        return NOT_REPRODUCED, "paper's change outside our prediction interval of one paired change", ci, pi
    if abs(mean) > hc:
        if math.copysign(1.0, mean) == math.copysign(1.0, paper):
            return REPRODUCED, "the mean change's CI excludes zero with the paper's sign", ci, pi
        return NOT_REPRODUCED, "the mean change's CI excludes zero with the opposite sign", ci, pi
    if not ci.contains(paper):
        return NOT_REPRODUCED, "no effect: the mean change's CI holds zero and excludes the paper's change", ci, pi
    return NOT_MEASURABLE, "the mean change's CI holds zero and the paper's change", ci, pi


def judge_trend(ens_change: Ensemble | PairedChange, paper_change: float, disc: float | None = None, *,
                disc_abs: float | None = None, level: float = LEVEL) -> Judgement:
    """A signed change between cases (per-packing r_k, e.g. from :func:`paired_change`).

    Reproduced: the paper's change lies in our prediction interval of one paired change
    AND the CI of our mean change excludes zero with the paper's sign. Not reproduced: the
    paper's change is outside the PI, or the CI excludes zero with the opposite sign, or
    "no effect" (the CI holds zero and excludes the paper's change). Otherwise not
    measurable. ``disc`` is relative to the quantity, so on r = a/b - 1 it is |1 + r| x disc
    (one bias, entering once: an upper bound, as a bias common to both cases cancels);
    it widens both intervals, as it would shift our mean change as much as one draw."""
    ens = ens_change.change if isinstance(ens_change, PairedChange) else ens_change
    if not (math.isfinite(paper_change) and paper_change != 0):
        raise ValueError(f"judge_trend: the paper's change must be signed, got {paper_change}")
    if ens.n < 2:
        return Judgement(NOT_MEASURABLE, f"{ens.note()}: a spread needs 2 paired packings", None, ens.mean)
    m, s, n = ens.mean, ens.sd, ens.n
    e = _systematic(disc, disc_abs, 1.0 + m)
    verdict, why, ci, pi = _trend(m, s, n, paper_change, e or 0.0, level)
    text = (f"{why}: mean {100 * m:+.1f} %, CI {fmt_interval(*ci)}, PI {fmt_interval(*pi)}, "
            f"paper {100 * paper_change:+.1f} % ({ens.note()}; "
            f"{'discretisation unmeasured' if e is None else f'discretisation {100 * e:.1f} % in quadrature'})")
    if verdict != NOT_MEASURABLE:
        return Judgement(verdict, text, None, m, pi, ci)
    k, words = _search(lambda j: _trend(m, s, j, paper_change, e or 0.0, level)[0] != NOT_MEASURABLE, n)
    if k is None and e is not None:
        # With infinitely many packings the CI tends to +-e and the PI to +-hypot(z sd, e):
        # when neither can decide then, the discretisation error, not N, is the limit.
        z = float(stats.norm.ppf(0.5 * (1.0 + level)))
        if e >= abs(m) and e >= abs(paper_change - m) and math.hypot(z * s, e) >= abs(paper_change - m):
            words = "no number of packings would decide: the discretisation error limits"
    return Judgement(verdict, f"{text}; {words}", k, m, pi, ci)


def clopper_pearson(k: int | np.ndarray, n: int | np.ndarray, level: float = LEVEL) -> tuple:
    """The exact (Clopper-Pearson) two-sided interval of a binomial fraction k / n."""
    k, n = np.asarray(k, float), np.asarray(n, float)
    a = 0.5 * (1.0 - level)
    with np.errstate(invalid="ignore"):
        lo = np.where(k > 0, stats.beta.ppf(a, k, n - k + 1), 0.0)
        hi = np.where(k < n, stats.beta.ppf(1.0 - a, k + 1, n - k), 1.0)
    return (float(lo), float(hi)) if lo.ndim == 0 else (lo, hi)


def _nearest_count(p: float, n: int) -> int:
    """The success count out of n whose fraction is nearest p; a tie goes toward n / 2, the
    harder case to decide."""
    lo = math.floor(p * n)
    cands = sorted({min(max(lo, 0), n), min(lo + 1, n)}, key=lambda k: (round(abs(k / n - p), 12), abs(k - n / 2)))
    return cands[0]


def _fraction(k: int, n: int, holds_if: str, level: float) -> tuple[str, Interval]:
    iv = Interval(*clopper_pearson(k, n, level))
    above, below = iv.lo > 0.5, iv.hi < 0.5
    if holds_if == "minority":
        above, below = below, above
    return (REPRODUCED if above else NOT_REPRODUCED if below else NOT_MEASURABLE), iv


def judge_fraction(successes: int, n: int, claim_holds_if: str = "majority", level: float = LEVEL) -> Judgement:
    """A qualitative claim read per packing (true on ``successes`` of ``n``): reproduced when
    the fraction's exact interval lies above 1/2 ("majority"; below it for "minority"), not
    reproduced when on the other side, not measurable when it holds 1/2."""
    if claim_holds_if not in ("majority", "minority"):
        raise ValueError(f"claim_holds_if: 'majority' or 'minority', got {claim_holds_if!r}")
    if not (0 <= successes <= n):
        raise ValueError(f"judge_fraction: 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return Judgement(NOT_MEASURABLE, "no packing could be read", None)
    p = successes / n
    verdict, iv = _fraction(successes, n, claim_holds_if, level)
    text = (f"true on {successes} of {n} packings ({100 * p:.0f} %), {100 * level:.0f} % Clopper-Pearson "
            f"{fmt_interval(*iv, sign=False)}, claim holds if a {claim_holds_if}")
    if verdict != NOT_MEASURABLE:
        return Judgement(verdict, text, None, p, iv)
    if p == 0.5:
        return Judgement(verdict, f"{text}; the fraction is exactly 1/2: no number of packings would decide",
                         None, p, iv)
    k, words = _search(lambda j: _fraction(_nearest_count(p, j), j, claim_holds_if, level)[0] != NOT_MEASURABLE,
                       n)
    return Judgement(verdict, f"{text}; {words}", k, p, iv)


def fmt_interval(lo: float, hi: float, scale: float = 100.0, unit: str = "%", digits: int = 1,
                 sign: bool = True) -> str:
    """``[+12.3, +45.6] %`` for a table; ``?`` for an unmeasured bound."""
    f = f"{{:{'+' if sign else ''}.{digits}f}}"
    b = [f.format(x * scale) if math.isfinite(x) else "?" for x in (lo, hi)]
    return f"[{b[0]}, {b[1]}]{(' ' + unit) if unit else ''}"
