"""What every criterion shares: the claim record, a criterion's answer, the study read at
one time, and the quantities read at a time ``t`` (also for the replicates' spreads)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ... import measure as ms
from ..horizon import DEFAULT_PEAK_RULE, Horizon, smooth, smoothed_peak, smoothing_window
from ..study import Missing, Run, Study
from .ensemble import Ensemble, Judgement, PairedChange, paired_change
from .uncertainty import Discretisation

__all__ = ["COLUMNS", "VERDICTS", "KINDS", "MIN_REPLICATES", "LAB_PHI", "FRAGILITY", "Claim", "Verdict",
           "Evaluation", "settlement", "smoothed", "surge", "peak_at", "peak_surge", "retention", "flanks"]

COLUMNS = ("horizon", "t_s", "kind", "id", "claim", "paper_value", "ours", "uncertainty", "criterion", "verdict",
           "n", "ci90", "pi90", "pair_correlation", "packings_to_decide", "darcy",
           "verdict_0.75x", "verdict_1.25x", "fragile", "verdict_old_bands")
VERDICTS = ("reproduced", "not reproduced", "not measurable", "not applicable")
# The three kinds of line: a prediction is counted; an anchor (a number the model was
# fitted to: the calibration target, the horizon's own fall) and a sanity check (a property
# any bed settled under gravity has) are stated, never counted.
KINDS = ("prediction", "anchor", "sanity")

LAB_PHI = 28.9          # deg, the lab sand's friction angle (Table 1, Sec. 2.1)
# A spread is measured on at least this many of the baseline's replicates whose opening
# flowed (range over mean of three draws: about 1.7 standard deviations).
MIN_REPLICATES = 3
# Reading times, as fractions of the horizon, at which a verdict must hold not to be fragile.
FRAGILITY = (0.75, 1.25)


@dataclass
class Claim:
    id: str
    claim: str
    paper_value: str
    criterion: str
    kind: str = "prediction"
    ours: str = ""
    uncertainty: str = ""
    verdict: str = "not measurable"
    quote: str = ""
    horizon: str = ""
    t_s: float = math.nan
    value: float = math.nan
    u: float = math.nan
    paper: float = math.nan
    verdict_lo: str = ""
    verdict_hi: str = ""
    fragile: str = ""
    verdict_old: str = ""
    n: str = ""                   # packings read (and left out) per case or pair
    ci90: str = ""                # the 90 % confidence interval of our mean (value, change or fraction)
    pi90: str = ""                # the 90 % prediction interval of one realisation
    pair_correlation: str = ""    # Pearson r of the paired cases' values over the packings
    packings_to_decide: str = ""  # for "not measurable": how many packings would decide it
    darcy: str = ""               # "past the orifice bound": read where no porous-flow law holds; not counted

    _ATTR = {"verdict_0.75x": "verdict_lo", "verdict_1.25x": "verdict_hi", "verdict_old_bands": "verdict_old"}

    @property
    def band(self) -> tuple:
        return (self.value - self.u, self.value + self.u)

    def row(self) -> dict:
        return {k: getattr(self, self._ATTR.get(k, k)) for k in COLUMNS}

    def blank(self) -> "Claim":
        """A copy of the template fields only."""
        return Claim(self.id, self.claim, self.paper_value, self.criterion, self.kind)


class Verdict(NamedTuple):
    """A criterion's answer at one time.

    ``ours``: what was measured, in words; ``ok``: the criterion holds; ``value`` +- ``u``:
    the claim's plotted quantity and its uncertainty beside ``paper`` (its paper value or
    threshold); ``effect`` / ``spread`` (relative, >= 0): "not measurable" when the effect
    does not exceed the replicates' spread; ``unmeasurable``: a reason the verdict cannot be
    given (e.g. the uncertainty could not be measured); ``uncertainty``: its statement;
    ``legacy``: the verdict under the previous fixed bands on the same measurement (None:
    the criterion did not change)."""

    ours: str
    ok: bool
    value: float = math.nan
    u: float = math.nan
    paper: float = math.nan
    effect: float | None = None
    spread: float | None = None
    unmeasurable: str = ""
    uncertainty: str = ""
    legacy: bool | None = None
    judgement: Judgement | None = None   # the ensemble's verdict, where the criterion gives one
    stats: dict | None = None            # n, ci90, pi90, pair_correlation for the table


@dataclass
class Evaluation:
    """A study read at one horizon, with the discretisation errors and the peak rule."""

    study: Study
    horizon: Horizon
    disc: Discretisation = field(default_factory=Discretisation)
    peak_rule: str = DEFAULT_PEAK_RULE
    _reps: list = field(default=None, repr=False)
    _split: tuple = field(default=None, repr=False)
    _darcy: str = field(default=None, repr=False)   # the reading's flow regime (registry.darcy_state)

    @property
    def t(self) -> float:
        return self.horizon.t

    def at(self, t: float) -> "Evaluation":
        """The same study read at another time (replicates shared)."""
        ev = Evaluation(self.study, Horizon(self.horizon.name, float(t), self.horizon.rule,
                                            self.horizon.replicate_times, self.horizon.peak_rule),
                        self.disc, self.peak_rule)
        ev._reps, ev._split = self._reps, self._split
        return ev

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

    def _jam_note(self) -> str:
        flowing, jammed = self.flowing_replicates()
        if not jammed:
            return ""
        return (f"; {len(jammed)} of {len(flowing) + len(jammed)} replicates jammed at once "
                f"(seed {', '.join(str(r.seed) for r in jammed)}), not in the spread")

    def replicate_values(self, quantity) -> tuple[np.ndarray | None, str]:
        """``quantity(run, t)`` on each flowing replicate of the baseline (finite values
        only), and a note; ``None`` with fewer than MIN_REPLICATES of them."""
        flowing, jammed = self.flowing_replicates()
        if len(flowing) < MIN_REPLICATES:
            return None, (f"replicate spread not measured ({len(flowing)} flowing of {MIN_REPLICATES} "
                          f"baseline replicates needed{self._jam_note()})")
        v = np.array([quantity(r, self.t) for r in flowing], float)
        v = v[np.isfinite(v)]
        if v.size < MIN_REPLICATES:
            return None, "replicate spread not measurable (non-finite values)" + self._jam_note()
        return v, f"n = {v.size} flowing{self._jam_note()}"

    def spread(self, quantity) -> tuple[float | None, str]:
        """Range over |mean| of ``quantity(run, t)`` across the baseline's replicates whose
        opening flowed, and a note; ``None`` with fewer than MIN_REPLICATES of them."""
        v, note = self.replicate_values(quantity)
        if v is None:
            return None, note
        if not np.mean(v):
            return None, "replicate spread not measurable (zero mean)" + self._jam_note()
        sp = float((v.max() - v.min()) / abs(v.mean()))
        return sp, f"baseline replicate spread {100 * sp:.1f} % ({note})"

    # ---- the ensemble: every case on the baseline's packings ----------------------------
    def packing_seeds(self) -> list[int]:
        """The bed seeds of the ensemble: the baseline's realisations (every case of the
        default runs on the same ones)."""
        return sorted({r.seed for r in self.replicates()})

    def packings(self, run: Run) -> list[Run | None]:
        """``run``'s realisation on each packing of the ensemble, None where it is missing
        or its opening jammed at once (the other outcome of a bimodal scene, counted apart)."""
        key = ("packings", id(run))
        cache = self.study.__dict__.setdefault("_packing_cache", {})
        if key not in cache:
            by_seed = {r.seed: r for r in self.study.replicates(run)}
            out = []
            for seed in self.packing_seeds():
                r = by_seed.get(seed)
                out.append(None if r is None or r.opening_jammed() else r)
            cache[key] = out
        return cache[key]

    def values(self, quantity, run: Run, t: float | None = None) -> Ensemble:
        """``quantity(realisation, t)`` on every packing of ``run`` (NaN where it jammed, is
        missing or ended before ``t``)."""
        t = self.t if t is None else float(t)
        out = []
        for r in self.packings(run):
            if r is None or t > run_end(r) * (1 + 1e-9):
                out.append(math.nan)
            else:
                out.append(float(quantity(r, t)))
        return Ensemble(np.array(out, float), label=run.label)

    def paired(self, quantity, a: Run, b: Run, t: float | None = None) -> PairedChange:
        """``quantity(a) / quantity(b) - 1`` packing by packing."""
        return paired_change(self.values(quantity, a, t), self.values(quantity, b, t))

    def per_packing(self, runs: list[Run], predicate) -> tuple[int, int, int]:
        """``(successes, n, left out)``: ``predicate([realisation of each run])`` on every
        packing where all of ``runs`` flowed and lasted to the reading time."""
        cols = [self.packings(r) for r in runs]
        k = n = out = 0
        for rs in zip(*cols):
            if any(r is None or self.t > run_end(r) * (1 + 1e-9) for r in rs):
                out += 1
                continue
            try:
                ok = bool(predicate(list(rs)))
            except Missing:  # a packing that cannot be read is left out and counted
                out += 1
                continue
            n += 1
            k += ok
        return k, n, out

    def range_(self, quantity) -> tuple[float | None, str]:
        """Range (max - min, the quantity's units) across the flowing replicates, and a note."""
        v, note = self.replicate_values(quantity)
        if v is None:
            return None, note
        return float(v.max() - v.min()), note


# ---- helpers ------------------------------------------------------------------------
def pct(x):
    return f"{100 * x:+.1f} %"


def kpa(x):
    return f"{x / 1e3:.1f} kPa"


def monotone(vals, decreasing=True):
    d = np.diff(np.asarray(vals, float))
    return bool(np.all(d < 0) if decreasing else np.all(d > 0))


def geometry(study):
    g = study.geometry()
    return g, g["pipe_z"] + 0.5 * g["pipe_diameter"]


def mean_diameter(run: Run) -> float:
    pc = run.config().get("scene", run.config()).get("particles", {}) if run.config() else {}
    scale = pc.get("particle_scale", run.attrs.get("particle_scale", 1.0))
    return (pc.get("r_min", 0.006) + pc.get("r_max", 0.009)) * scale


def leakage(run: Run) -> dict:
    c = run.config()
    return c.get("leakage", {}) if c else {}


def settlement_threshold(run: Run) -> float:
    return float(leakage(run).get("settlement_threshold_diameters", 1.0)) * mean_diameter(run)


def run_end(run: Run) -> float:
    return float(run.series("t")[-1])


# ---- quantities at a time t (also used for the replicate spreads) --------------------
def settlement(run: Run, t: float) -> float:
    return run.at("max_settlement", t)


def _smoothed_series(run: Run, name: str):
    """A series on the moving average the horizon uses (window from the whole run);
    computed once per run and series."""
    key = ("smoothed", name)
    if key not in run._cache:
        ts = run.series("t")
        run._cache[key] = (ts, smooth(ts, run.series(name), run.smoothing_window()))
    return run._cache[key]


def smoothed(run: Run, name: str, t: float) -> float:
    """A recorded series on the horizon's moving average, at ``t``."""
    ts, ys = _smoothed_series(run, name)
    return float(np.interp(t, ts, ys))


def surge(run: Run, name: str, t: float) -> float:
    """The largest value of a recorded series' moving average up to ``t``."""
    ts, ys = _smoothed_series(run, name)
    k = run.sample_index(t) + 1
    return float(np.nanmax(ys[:k])) if k else math.nan


def peak_at(run: Run, t: float, rule: str = DEFAULT_PEAK_RULE) -> float:
    """The peak vertical stress of ``rule`` (horizon.PEAK_RULES) on its moving average at ``t``."""
    ts, ys = smoothed_peak(run, rule)
    return float(np.interp(t, ts, ys))


def peak_surge(run: Run, t: float, rule: str = DEFAULT_PEAK_RULE) -> float:
    """The surge of ``rule``'s peak: the largest value of its moving average up to ``t``."""
    ts, ys = smoothed_peak(run, rule)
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


# ---- the ensemble's verdicts in the table ---------------------------------------------
def combine(parts: list[Judgement], reason: str = "") -> Judgement:
    """One verdict of several criteria that must all hold: not reproduced when one fails,
    reproduced when all hold, otherwise not measurable (decided by the largest ensemble any
    undecided part needs; None when one of them cannot say)."""
    from .ensemble import NOT_MEASURABLE, NOT_REPRODUCED, REPRODUCED
    verdicts = [j.verdict for j in parts]
    if NOT_REPRODUCED in verdicts:
        v = NOT_REPRODUCED
    elif all(x == REPRODUCED for x in verdicts):
        v = REPRODUCED
    else:
        v = NOT_MEASURABLE
    need = None
    if v == NOT_MEASURABLE:
        undecided = [j.packings_to_decide for j in parts if j.verdict == NOT_MEASURABLE]
        need = None if any(k is None for k in undecided) else max(undecided)
    text = reason or "; ".join(j.reason for j in parts)
    if not parts:
        return Judgement(v, text, need)
    return Judgement(v, text, need, parts[0].estimate, parts[0].interval)


def _iv(iv, scale: float, digits: int, unit: str, sign: bool = False) -> str:
    if iv is None or not (math.isfinite(iv[0]) and math.isfinite(iv[1])):
        return ""
    f = f"{{:{'+' if sign else ''}.{digits}f}}"
    return f"[{f.format(iv[0] * scale)}, {f.format(iv[1] * scale)}]{(' ' + unit) if unit else ''}"


def value_stats(ens: Ensemble, j: Judgement, scale: float = 1.0, unit: str = "", digits: int = 3,
                label: str = "") -> dict:
    """The table's n / CI / PI cells of a value judged on one case's packings."""
    pre = f"{label}: " if label else ""
    ci, pi = _iv(ens.ci(), scale, digits, unit), _iv(j.interval, scale, digits, unit)
    return {"n": pre + ens.note(), "ci90": pre + ci if ci else "", "pi90": pre + pi if pi else "",
            "pair_correlation": ""}


def change_stats(pc: PairedChange, j: Judgement, label: str = "") -> dict:
    """The table's cells of a paired change (in %)."""
    pre = f"{label}: " if label else ""
    gain = pc.pairing_gain
    corr = (f"{pre}r = {pc.correlation:.2f}" if math.isfinite(pc.correlation) else f"{pre}r unmeasured") + \
        (f" (pairing narrows the change's interval {gain:.1f}x)" if math.isfinite(gain) else "")
    left = f", {pc.n_left_out} pair(s) with a jammed or missing member left out" if pc.n_left_out else ""
    ci, pi = _iv(j.ci, 100, 1, "%", True), _iv(j.interval, 100, 1, "%", True)
    return {"n": f"{pre}{pc.change.n} pairs{left}", "ci90": pre + ci if ci else "", "pi90": pre + pi if pi else "",
            "pair_correlation": corr}


def fraction_stats(k: int, n: int, left_out: int, j: Judgement, label: str = "") -> dict:
    pre = f"{label}: " if label else ""
    left = f" ({left_out} left out: a case jammed or ended early)" if left_out else ""
    ci = _iv(j.interval, 100, 0, "%")
    return {"n": f"{pre}{k} of {n} packings{left}", "ci90": pre + ci if ci else "", "pi90": "",
            "pair_correlation": ""}


def merge_stats(*parts: dict) -> dict:
    """Cells of several parts joined with "; "."""
    out = {}
    for key in ("n", "ci90", "pi90", "pair_correlation"):
        out[key] = "; ".join(p[key] for p in parts if p.get(key))
    return out


def judged(ours: str, j: Judgement, stats: dict, value=math.nan, u=math.nan, paper=math.nan,
           uncertainty: str = "") -> Verdict:
    """A Verdict carrying the ensemble's judgement."""
    from .ensemble import REPRODUCED
    return Verdict(ours, j.verdict == REPRODUCED, value, u, paper, uncertainty=uncertainty or j.reason,
                   judgement=j, stats=stats)


def judge_sign(ens: Ensemble, sign: int = 1, what: str = "the mean") -> Judgement:
    """A sign the paper states without a value: reproduced when our 90 % CI of the mean lies
    on the paper's side of zero, not reproduced when on the other, otherwise not measurable
    with the packings that would decide it at the observed mean and sd."""
    from scipy import stats as st
    from .ensemble import NOT_MEASURABLE, NOT_REPRODUCED, PACKINGS_CAP, REPRODUCED
    ci = ens.ci()
    if not ci.measured:
        return Judgement(NOT_MEASURABLE, f"{what}: {ens.note()}, a CI needs 2 packings", None, ens.mean)
    lo, hi = (ci.lo, ci.hi) if sign > 0 else (-ci.hi, -ci.lo)
    text = f"{what} {ens.mean:.4g}, CI90 [{ci.lo:.4g}, {ci.hi:.4g}] ({ens.note()})"
    if lo > 0:
        return Judgement(REPRODUCED, text + ": the paper's sign", None, ens.mean, ci)
    if hi < 0:
        return Judgement(NOT_REPRODUCED, text + ": the opposite sign", None, ens.mean, ci)
    m, s = abs(ens.mean), ens.sd
    need = next((k for k in range(ens.n + 1, PACKINGS_CAP + 1)
                 if st.t.ppf(0.95, k - 1) * s / math.sqrt(k) < m), None) if m > 0 else None
    words = f"{need} packings would decide" if need else f"more than {PACKINGS_CAP} packings would be needed"
    return Judgement(NOT_MEASURABLE, f"{text}: holds zero; {words}", need, ens.mean, ci)
