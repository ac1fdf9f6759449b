"""The particle-size ladder: one case at a series of particle scales down to the paper's disks.

A run at ``particle_scale`` s > 1 is a proxy of the paper's model: its disks and openings
are s times larger (W/d kept), so its answers are the paper's only where they stop moving
with s. The ladder runs the baseline (case 2 of Table 3) at each rung on packings of its
own (bed seeds ``bed.seed + k``; a packing whose opening jams at once is the scene's other
outcome and is counted apart) and reads every run two ways:

* **matched state**: at the run's own calibrated horizon (the claims' rule,
  :func:`leakdem.report.horizon.calibrated_horizon` on the run alone), so every rung is
  read at the same point of its own evolution;
* **matched paper time**: at one paper time for all, each run's time multiplied by
  s^1.5 (Beverloo's law: openings s times wider drain s^1.5 times faster); the paper time
  is the median own horizon of the rung at the profile's scale (or of all rungs).

From the same runs it measures the **time law**: when a scaled run reaches a given eroded
mass, settlement or its own horizon, t_s = c * s^-alpha; ``alpha`` is fitted by least
squares on log t against log s with one intercept per level (eroded mass and settlement
at 25, 50, 75 and 100 % of the median reached at the horizons, and the horizon itself),
and compared with Beverloo's 1.5. Each result at matched state is **carried to scale 1**
by a line in s through the finest three rungs (first-order Richardson extrapolation; a
line, because three rungs cannot also fix an order), with the fit's standard error and
the finest rung's replicate spread as its uncertainty; the profile scale's deviation
from it is written as ``discretisation.csv`` (quantity, rel_error, source), which the
claims take as the discretisation part of their uncertainty.

One file of about 700 lines: the plan, the reading of a run, the extrapolation and the
tables are one study's steps, each used by the next (the time law, the anchor, the claims
down the ladder and the change ladder live beside it).
"""
from __future__ import annotations

import copy
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..config import section_from_dict
from ..errors import ConfigError
from ..io import save_figure
from .convergence import Variant, add_study_arguments, parse_runs

__all__ = ["LadderConfig", "plan_ladder", "plan_change_ladder", "change_run_name", "MIN_RUN_S", "plan_anchor", "anchor_name", "read_ladder_run", "fit_time_exponent", "extrapolate",
           "summarise_ladder", "write_ladder", "QUANTITIES", "BEVERLOO_EXPONENT"]

BEVERLOO_EXPONENT = 1.5
# Result -> (series, unit, label); read on the horizon's moving average where noisy.
QUANTITIES = {
    "max_settlement": ("max_settlement", "m", "max settlement"),
    "pit_width": ("pit_width", "m", "pit width"),
    "removed_mass": ("removed_mass", "kg/m", "eroded mass"),
    "peak_szz": (None, "Pa", "peak vertical stress above the pipe (the horizon's)"),
    "shoulder_szz": (None, "Pa", "shoulder vertical stress (mean of both sides)"),
    "domain_peak_szz": ("peak_szz", "Pa", "recorded domain peak vertical stress"),
    "R_H": ("R_H", "1", "R_H"),
    "R_V": ("R_V", "1", "R_V"),
    "horizon": (None, "s", "own calibrated horizon (paper time)"),
}
SMOOTHED = ("domain_peak_szz",)
LEVEL_FRACTIONS = (0.25, 0.5, 0.75, 1.0)
COST = ("cpu_seconds", "wall_seconds", "particle_steps", "n_particles_initial", "steps")


@dataclass(frozen=True)
class LadderConfig:
    """Settings of the particle-size ladder (``snakemake -j2 ladder``).

    case : the case run at every rung (a key of ``cases``, with water); particle_scale :
    the rungs (-; 1 is the paper's disks); replicates : packings per rung; rung_replicates :
    packings of single rungs (scale as a string -> count), overriding ``replicates``;
    paper_duration : length of every run in paper seconds (scaled time x s^1.5);
    anchor_particle_scale, anchor_paper_duration, anchor_checkpoint_interval : the anchor
    (target ``anchor``), the case on the first packing at the paper's disks, its length
    in paper seconds and the scaled seconds between its checkpoints; change_cases,
    change_particle_scale : the cases run beside ``case`` on the same packings at these
    rungs (target ``change_ladder``), so that a change between two cases is carried to
    scale 1 as the ladder carries the baseline's values.
    """

    case: str = "2"
    particle_scale: tuple = (5.0, 4.0, 3.0, 2.5, 2.0, 1.5)
    replicates: int = 3
    rung_replicates: dict = field(default_factory=dict)
    paper_duration: float = 28.0
    anchor_particle_scale: float = 1.0
    anchor_paper_duration: float = 4.0
    anchor_checkpoint_interval: float = 0.25
    change_cases: tuple = ()
    change_particle_scale: tuple = ()

    def __post_init__(self):
        scales = self.particle_scale
        if (not isinstance(scales, (tuple, list)) or len(set(scales)) < 3
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 for v in scales)):
            raise ConfigError("ladder.particle_scale", list(scales) if isinstance(scales, (tuple, list)) else scales,
                              "at least three distinct particle scales > 0")
        if isinstance(self.replicates, bool) or not isinstance(self.replicates, int) or self.replicates < 1:
            raise ConfigError("ladder.replicates", self.replicates, "an integer >= 1")
        for key, n in dict(self.rung_replicates).items():
            try:
                s = float(key)
            except (TypeError, ValueError):
                s = math.nan
            if not any(math.isclose(s, float(v)) for v in scales):
                raise ConfigError(f"ladder.rung_replicates.{key}", n, f"a rung of ladder.particle_scale {list(scales)}")
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ConfigError(f"ladder.rung_replicates.{key}", n, "an integer >= 1")
        if isinstance(self.paper_duration, bool) or not self.paper_duration > 0:
            raise ConfigError("ladder.paper_duration", self.paper_duration, "paper seconds > 0")
        cases = self.change_cases
        if not isinstance(cases, (tuple, list)) or any(not isinstance(c, str) or c == self.case for c in cases):
            raise ConfigError("ladder.change_cases", list(cases) if isinstance(cases, (tuple, list)) else cases,
                              f"a list of case names (strings) other than ladder.case {self.case!r}")
        rungs = self.change_particle_scale
        if not isinstance(rungs, (tuple, list)) or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not any(math.isclose(v, u) for u in scales)
                for v in rungs):
            raise ConfigError("ladder.change_particle_scale", list(rungs) if isinstance(rungs, (tuple, list)) else rungs,
                              f"rungs of ladder.particle_scale {list(scales)}")
        if cases and len(set(rungs)) < 2:
            raise ConfigError("ladder.change_particle_scale", list(rungs),
                              "at least two rungs when ladder.change_cases is set (a change is carried by a line in s)")
        for key, what in (("anchor_particle_scale", "a particle scale > 0"),
                          ("anchor_paper_duration", "paper seconds > 0"),
                          ("anchor_checkpoint_interval", "scaled seconds > 0")):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise ConfigError(f"ladder.{key}", v, what)

    @classmethod
    def from_dict(cls, data) -> "LadderConfig":
        data = dict(data or {})
        if "case" in data and not isinstance(data["case"], str):
            data["case"] = str(data["case"])
        if isinstance(data.get("change_cases"), (list, tuple)):
            data["change_cases"] = [str(c) for c in data["change_cases"]]
        if isinstance(data.get("rung_replicates"), dict):
            data["rung_replicates"] = {str(k): v for k, v in data["rung_replicates"].items()}
        return section_from_dict(cls, data, "ladder")

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}

    def packings(self, scale: float) -> int:
        for key, n in dict(self.rung_replicates).items():
            if math.isclose(float(key), float(scale)):
                return int(n)
        return int(self.replicates)


def rung_label(scale: float) -> str:
    return format(float(scale), "g")


def anchor_name(lad: LadderConfig) -> str:
    return f"anchor-s{rung_label(lad.anchor_particle_scale)}"


def plan_anchor(config: dict, lad: LadderConfig) -> dict[str, Variant]:
    """The anchor by name (``anchor-s<scale>``): the ladder's case on its first packing at
    ``anchor_particle_scale``, lasting ``anchor_paper_duration`` paper seconds, with a
    checkpoint every ``anchor_checkpoint_interval`` scaled seconds (a run of hours that
    resumes across stops)."""
    base = _case_base(config, lad.case, "ladder.case")
    base["leakage"]["checkpoint_interval"] = float(lad.anchor_checkpoint_interval)
    name = anchor_name(lad)
    return {name: _variant(base, name, lad.anchor_particle_scale, 0, lad.anchor_paper_duration, config)}


def plan_ladder(config: dict, lad: LadderConfig) -> dict[str, Variant]:
    """Every run of the ladder by name (``s<scale>-r<k>``): the profile's config with the
    one case, the rung's particle scale, bed seed ``bed.seed + k`` and a duration of
    ``paper_duration`` paper seconds (``leakage.duration`` set so that the run lasts
    paper_duration / s^1.5 scaled seconds under any time scaling of the profile), or
    ``MIN_RUN_S`` where that is longer."""
    base = _case_base(config, lad.case, "ladder.case")
    return {f"s{rung_label(s)}-r{k}": _variant(base, f"s{rung_label(s)}-r{k}", s, k, lad.paper_duration, config,
                                                MIN_RUN_S)
            for s in lad.particle_scale for k in range(lad.packings(s))}


def change_run_name(case: str, scale: float, k: int) -> str:
    return f"c{case}-s{rung_label(scale)}-r{k}"


def plan_change_ladder(config: dict, lad: LadderConfig) -> dict[str, tuple[Variant, str, str]]:
    """The runs of the change ladder by name (``c<case>-s<scale>-r<k>``), each with its case
    and the ladder run whose bed it shares (``s<scale>-r<k>``): every ``change_cases`` case
    at every ``change_particle_scale`` rung on that rung's packings, as long as the ladder's
    run on the same packing, so that a change is paired packing by packing and every case
    of a rung is read with the same smoothing."""
    out = {}
    for case in lad.change_cases:
        base = _case_base(config, case, "ladder.change_cases", water=False)
        for s in lad.change_particle_scale:
            for k in range(lad.packings(s)):
                name = change_run_name(case, s, k)
                out[name] = (_variant(base, name, s, k, lad.paper_duration, config, MIN_RUN_S), case,
                             f"s{rung_label(s)}-r{k}")
    return out


# The shortest rung run (scaled s): the horizon's full moving-average window needs three
# windows of run (leakage.report.horizon.FULL_WINDOW_RUN_S); a shorter run would be smoothed
# with a tenth of its length, so its rung would be read with another window than the others.
MIN_RUN_S = 3.0


def _case_base(config: dict, case: str, key: str, water: bool = True) -> dict:
    """The profile's config with one case, one replicate and no sweep."""
    if case not in config["cases"]:
        raise ConfigError(key, case, f"one of the configured cases {sorted(config['cases'])}")
    if water and config["cases"][case]["gwl"] <= 0:
        raise ConfigError(key, case, "a case with water (gwl > 0)")
    base = copy.deepcopy(config)
    base["cases"] = {case: {k: v for k, v in config["cases"][case].items() if k != "replicates"}}
    base["leakage"] = dict(base["leakage"], replicates=1)
    base["sweep"] = {}
    return base


def _variant(base: dict, name: str, scale: float, k: int, paper_duration: float, config: dict,
             min_scaled_s: float = 0.0) -> Variant:
    """One run: ``base`` at particle scale ``scale`` on packing k (bed seed bed.seed + k),
    lasting ``paper_duration`` paper seconds (at least ``min_scaled_s`` scaled seconds)."""
    from ..config import RunConfig
    cfg = copy.deepcopy(base)
    cfg["particles"] = dict(cfg["particles"], particle_scale=float(scale))
    cfg["bed"] = dict(cfg["bed"], seed=int(config["bed"]["seed"]) + k)
    cfg["leakage"]["duration"] = 0.0
    run = RunConfig.from_dict(cfg)
    cfg["leakage"]["duration"] = max(paper_duration / float(scale) ** BEVERLOO_EXPONENT, min_scaled_s) \
        * run.time_factor()
    return Variant(name, "particle_scale", float(scale), cfg, replicate=k, own_bed=True)


# ---------------------------------------------------------------------------- one run
def _smoothed(run, t_series, y, t):
    from ..report.horizon import smooth, smoothing_window
    return float(np.interp(t, t_series, smooth(t_series, y, smoothing_window(t_series))))


def _first_crossing(t, y, level) -> float:
    """First time (s) the series reaches ``level`` (linear between samples); NaN if never."""
    y = np.asarray(y, float)
    k = np.nonzero(np.isfinite(y) & (y >= level))[0]
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0 or y[k] == y[k - 1]:
        return float(t[k])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def _state(run, t) -> dict:
    """Every quantity of ``QUANTITIES`` but the horizon, at scaled time ``t`` (s)."""
    ts = run.series("t")
    out = {}
    for q, (name, _, _) in QUANTITIES.items():
        if name is None:
            continue
        y = run.series(name)
        out[q] = _smoothed(run, ts, y, t) if q in SMOOTHED else float(np.interp(t, ts, y))
    # The peak the horizon reads and the shoulders the claims read (measurement circles
    # above the pipe, on the horizon's moving average: leakdem.report.horizon, claims.stress).
    from ..report.claims.stress import shoulders_at
    from ..report.horizon import smoothed_peak
    tp, yp = smoothed_peak(run)
    out["peak_szz"] = float(np.interp(t, tp, yp))
    sh = shoulders_at(run, t, run.geometry())
    out["shoulder_szz"] = float(np.nanmean([sh["left"][0], sh["right"][0]]))
    if run.has("fabric/counts_domain"):
        from ..report.claims import retention
        _, out["R_H"], out["R_V"], _ = retention(run, t)
    return out


def read_ladder_run(path, scale: float, benchmark=None) -> dict:
    """One run's own horizon, its state there, its curves and its cost.

    ``scale`` is the run's particle scale; times in the returned curves are scaled
    seconds (multiply by ``scale**alpha`` for paper time)."""
    from ..report.horizon import calibrated_horizon
    from ..report.study import Missing, Run
    r = Run(path)
    t = r.series("t")
    out = {"path": str(path), "scale": float(scale), "jammed": bool(r.opening_jammed()),
           "t_end": float(t[-1])}
    try:
        out["horizon_scaled"] = calibrated_horizon([r]).t
    except Missing:
        out["horizon_scaled"] = math.nan
    out["horizon"] = out["horizon_scaled"] * scale ** BEVERLOO_EXPONENT
    out["own"] = _state(r, out["horizon_scaled"]) if math.isfinite(out["horizon_scaled"]) else {}
    out["curves"] = {"t": t, "removed_mass": r.series("removed_mass"), "max_settlement": r.series("max_settlement")}
    import h5py
    with h5py.File(path, "r") as f:
        for k in COST:
            out[k] = float(f.attrs.get(k, math.nan)) if k != "cpu_seconds" else math.nan
    # A run the ladder reuses from its profile (results/<profile>/cases/KEY.h5) has its
    # benchmark beside the profile's own (results/<profile>/benchmarks/cases/KEY.tsv).
    own_bench = Path(path).parent.parent / "benchmarks" / "cases" / f"{Path(path).stem}.tsv"
    for b_path in (benchmark, own_bench):
        if b_path is not None and Path(b_path).exists():
            import pandas as pd
            b = pd.read_csv(b_path, sep="\t")
            out["cpu_seconds"] = float(b["cpu_time"].iloc[-1])
            break
    out["_run"] = r
    return out


# ---------------------------------------------------------------------------- the law
def fit_time_exponent(runs: list[dict], quantities=("removed_mass", "max_settlement", "horizon")) -> dict:
    """Least-squares exponent alpha of t_scaled = c_level * s^-alpha.

    For each quantity the levels are ``LEVEL_FRACTIONS`` of the median value the flowing
    runs reach at their own horizons (``horizon``: the horizon time itself, one level).
    One intercept per level, a common slope; returns ``{quantity: (alpha, se, n)}`` plus
    ``"all"`` (every quantity together)."""
    flowing = [r for r in runs if not r["jammed"] and math.isfinite(r["horizon_scaled"])]
    rows = {}  # quantity -> list of (level id, log s, log t)
    for q in quantities:
        pts = []
        if q == "horizon":
            pts = [(0, math.log(r["scale"]), math.log(r["horizon_scaled"])) for r in flowing]
        else:
            ref = float(np.median([r["own"][q] for r in flowing])) if flowing else math.nan
            for li, f in enumerate(LEVEL_FRACTIONS):
                for r in flowing:
                    tc = _first_crossing(r["curves"]["t"], r["curves"][q], f * ref)
                    if math.isfinite(tc) and tc > 0:
                        pts.append((li, math.log(r["scale"]), math.log(tc)))
        rows[q] = pts
    out = {q: _slope(p) for q, p in rows.items()}
    allpts = [(f"{q}{li}", ls, lt) for q, p in rows.items() for li, ls, lt in p]
    out["all"] = _slope(allpts)
    return out


def _slope(pts) -> tuple[float, float, int]:
    """Common slope -alpha over groups (first element of each point) with own intercepts."""
    if len(pts) < 3:
        return math.nan, math.nan, len(pts)
    groups = sorted({g for g, _, _ in pts}, key=str)
    gi = {g: k for k, g in enumerate(groups)}
    A = np.zeros((len(pts), 1 + len(groups)))
    y = np.empty(len(pts))
    for n, (g, ls, lt) in enumerate(pts):
        A[n, 0] = ls
        A[n, 1 + gi[g]] = 1.0
        y[n] = lt
    if np.linalg.matrix_rank(A) < A.shape[1]:
        return math.nan, math.nan, len(pts)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = len(pts) - A.shape[1]
    if dof <= 0:
        return float(-coef[0]), math.nan, len(pts)
    res = y - A @ coef
    s2 = float(res @ res) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(-coef[0]), float(math.sqrt(cov[0, 0])), len(pts)


# ---------------------------------------------------------------------------- to scale 1
def rung_stats(runs: list[dict], reading: str) -> dict:
    """``{scale: {quantity: (mean, spread, n)}}`` over each rung's flowing runs;
    spread = range / mean (the noise floor's measure; NaN with one run)."""
    out = {}
    for s in sorted({r["scale"] for r in runs}, reverse=True):
        flow = [r for r in runs if r["scale"] == s and not r["jammed"] and r.get(reading)]
        d = {}
        for q in QUANTITIES:
            # the own horizon is a result of the run, not of its state at a reading time
            own_horizon = reading == "own" and q == "horizon"
            vals = np.array([r["horizon"] if own_horizon else r[reading].get(q, math.nan) for r in flow], float)
            vals = vals[np.isfinite(vals)]
            if vals.size:
                m = float(vals.mean())
                spread = float(np.ptp(vals) / abs(m)) if vals.size > 1 and m != 0 else math.nan
                d[q] = (m, spread, int(vals.size))
            else:
                d[q] = (math.nan, math.nan, 0)
        out[s] = d
    return out


def extrapolate(stats: dict, quantity: str, n_finest: int = 3) -> dict:
    """Value at scale 1 from a line in s through the finest ``n_finest`` rungs.

    Each rung's mean carries its standard error, std / sqrt(n) with the std estimated as
    half the rung's range (a rung of one run takes the median relative spread of the rungs
    with several); the intercept's uncertainty ``u`` combines that error, propagated through
    the weighted line, with the scatter of the rung means about the line (the unweighted
    fit's standard error, where three or more rungs leave a degree of freedom)."""
    pts = [(s, d[quantity][0], d[quantity][1], d[quantity][2]) for s, d in stats.items()
           if math.isfinite(d[quantity][0])]
    pts = sorted(pts)[:n_finest]
    if len(pts) < 2:
        return {"value": math.nan, "u": math.nan, "rungs": [p[0] for p in pts], "slope": math.nan, "se": math.nan}
    s = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    rel = np.array([p[2] for p in pts], float)
    n = np.array([p[3] for p in pts], float)
    pooled = [r for r, k in zip(rel, n) if k > 1 and math.isfinite(r)]
    all_spreads = [d[quantity][1] for d in stats.values() if d[quantity][2] > 1 and math.isfinite(d[quantity][1])]
    fill = float(np.median(pooled or all_spreads)) if (pooled or all_spreads) else math.nan
    rel = np.where(np.isfinite(rel) & (n > 1), rel, fill)
    sigma = 0.5 * rel * np.abs(y) / np.sqrt(np.maximum(n, 1.0))
    A = np.stack([np.ones_like(s), s - 1.0], axis=1)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    se = math.nan
    if len(pts) > 2:
        res = y - A @ coef
        se = math.sqrt(float(res @ res) / (len(pts) - 2) * np.linalg.inv(A.T @ A)[0, 0])
    v_prop = math.nan
    if np.all(np.isfinite(sigma)) and np.all(sigma > 0):
        W = np.diag(1.0 / sigma ** 2)
        v_prop = float(np.linalg.inv(A.T @ W @ A)[0, 0])
    parts = [v for v in (v_prop, se * se if math.isfinite(se) else math.nan) if math.isfinite(v)]
    u = math.sqrt(sum(parts)) if parts else math.nan
    return {"value": float(coef[0]), "u": u, "rungs": [float(x) for x in s], "slope": float(coef[1]), "se": se}


def summarise_ladder(runs: list[dict], profile_scale: float, alpha_reading: float = BEVERLOO_EXPONENT) -> dict:
    """Both readings, the time law, the extrapolation and the profile scale's error."""
    flowing = [r for r in runs if not r["jammed"] and math.isfinite(r["horizon_scaled"])]
    at_profile = [r["horizon"] for r in flowing if math.isclose(r["scale"], profile_scale)]
    pool = at_profile or [r["horizon"] for r in flowing]
    t_paper = float(np.median(pool)) if pool else math.nan
    for r in runs:
        ts = t_paper / r["scale"] ** alpha_reading
        r["matched"] = _state(r["_run"], ts) if math.isfinite(ts) and ts <= r["t_end"] else {}
    own = rung_stats(runs, "own")
    matched = rung_stats(runs, "matched")
    law = fit_time_exponent(runs)
    collapse = collapse_fits(runs, profile_scale)
    extra = {q: extrapolate(own, q) for q in QUANTITIES}
    errors = {}
    d_prof = own.get(min(own, key=lambda s: abs(s - profile_scale))) if own else None
    for q, e in extra.items():
        if d_prof is None or not math.isfinite(e["value"]) or e["value"] == 0:
            errors[q] = math.nan
            continue
        errors[q] = abs(d_prof[q][0] - e["value"]) / abs(e["value"])
    return {"t_paper": t_paper, "own": own, "matched": matched, "law": law, "collapse": collapse,
            "extrapolated": extra, "profile_error": errors, "profile_scale": profile_scale}


COLLAPSE_QUANTITIES = {"eroded mass": ("removed_mass",), "settlement": ("max_settlement",),
                       "both": ("removed_mass", "max_settlement")}


def collapse_fits(runs, profile_scale: float, n_boot: int | None = None) -> dict:
    """The whole-curve fits of the time law (:mod:`leakdem.studies.time_law`) on every rung
    and on the rungs up to the profile's scale: ``{rungs: {quantity: CollapseFit}}``."""
    from .time_law import N_BOOT, fit_by_collapse
    n = N_BOOT if n_boot is None else n_boot
    return {subset: {label: fit_by_collapse(runs, qs, n_boot=n, max_scale=ms)
                     for label, qs in COLLAPSE_QUANTITIES.items()}
            for subset, ms in (("all rungs", None), (f"rungs up to scale {profile_scale:g}", profile_scale))}


# ---------------------------------------------------------------------------- outputs
def _fmt(v, unit=""):
    if v is None or not math.isfinite(v):
        return "-"
    if unit == "Pa":
        return f"{v / 1e3:.1f} kPa"
    if unit == "kg/m":
        return f"{v:,.0f} kg/m"
    if unit == "m":
        return f"{v:.3f} m"
    if unit == "s":
        return f"{v:.2f} s"
    return f"{v:.3f}"


def _pct(x):
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"


def write_ladder(runs: list[dict], summary: dict, out_dir, profile: str = "", paper_step_seconds=math.nan,
                 lad: LadderConfig | None = None) -> None:
    """ladder.csv (every run, both readings, cost), ladder.md (the tables), ladder.png (the
    curves in paper time, Beverloo's and the fitted exponent) and discretisation.csv."""
    import pandas as pd
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for r in runs:
        row = {"run": Path(r["path"]).stem, "scale": r["scale"], "jammed": r["jammed"],
               "horizon_paper_s": r["horizon"], "horizon_scaled_s": r["horizon_scaled"], "t_end_s": r["t_end"]}
        for q in QUANTITIES:
            if q == "horizon":
                continue
            row[f"own_{q}"] = r["own"].get(q, math.nan)
            row[f"matched_{q}"] = r["matched"].get(q, math.nan)
        for k in COST:
            row[k] = r.get(k, math.nan)
        rows.append(row)
    from ..io import run_output_fields
    prov = run_output_fields()  # every row: the date, revision and machine of this table
    pd.DataFrame([{**r, **prov} for r in rows]).to_csv(out / "ladder.csv", index=False)
    from ..report.claims.uncertainty import QUANTITIES as CLAIM_QUANTITIES
    disc = []  # the quantities the claims read (the recorded domain peak is not one)
    for q, e in summary["extrapolated"].items():
        err = summary["profile_error"][q]
        if math.isfinite(err) and q in CLAIM_QUANTITIES:
            disc.append({"quantity": q, "rel_error": err,
                         "source": f"ladder: particle_scale {summary['profile_scale']:g} against the line through "
                                   f"scales {', '.join(format(s, 'g') for s in e['rungs'])} at 1", **prov})
    pd.DataFrame(disc, columns=["quantity", "rel_error", "source", *prov]).to_csv(out / "discretisation.csv",
                                                                                index=False)
    (out / "ladder.md").write_text(_markdown(runs, summary, profile, paper_step_seconds, lad))
    _plot(runs, summary, out / "ladder.png")


def _command(argv) -> str:
    """A study's command line with its --run list counted, not spelled out."""
    rest, skip, n = [], False, 0
    for a in argv[1:]:
        if skip:
            skip = False
            continue
        if a == "--run" or a.startswith("--run="):
            skip, n = a == "--run", n + 1
            continue
        rest.append(a if " " not in a else repr(a))
    return "leakdem " + " ".join(rest) + (f" (and {n} --run NAME=ARTEFACT)" if n else "")


def _markdown(runs, summary, profile, paper_step_seconds, lad) -> str:
    own, matched = summary["own"], summary["matched"]
    import sys

    from ..io import run_output_header
    L = [f"# Particle-size ladder{f' ({profile} profile)' if profile else ''}", ""]
    L += run_output_header(_command(sys.argv), [r["_run"].attrs.get("git_revision", "") for r in runs if "_run" in r])
    if lad is not None:
        L += [f"Case {lad.case}, rungs {', '.join(sorted({rung_label(r['scale']) for r in runs}, key=float, reverse=True))}; "
              f"every run lasts {lad.paper_duration:g} paper seconds (scaled time x s^1.5), or {MIN_RUN_S:g} scaled "
              "seconds where that is longer. Paper time is scaled time x s^1.5 (Beverloo) throughout; the fitted "
              "exponent is below.", ""]
    n_jam = sum(r["jammed"] for r in runs)
    L += [f"{len(runs)} runs, {n_jam} jammed (counted apart, not in any mean). Spread: range over mean of a "
          "rung's flowing runs.", ""]
    qs = [q for q in QUANTITIES]
    for title, stats, note in (
            ("At each run's own calibrated horizon (matched state)", own, ""),
            (f"At matched paper time ({summary['t_paper']:.1f} paper s, each run at that / s^1.5)", matched,
             "a run that ends before it gives -")):
        L += [f"## {title}", ""]
        if note:
            L += [f"({note})", ""]
        L += ["| scale | runs | " + " | ".join(QUANTITIES[q][2] for q in qs) + " |",
              "|---|---|" + "---|" * len(qs)]
        for s, d in stats.items():
            n = max(v[2] for v in d.values())
            cells = []
            for q in qs:
                m, sp, _ = d[q]
                unit = QUANTITIES[q][1]
                cells.append(_fmt(m, unit) + (f" (+-{100 * sp / 2:.1f} %)" if math.isfinite(sp) else ""))
            L.append(f"| {rung_label(s)} | {n} | " + " | ".join(cells) + " |")
        L.append("")
    L += ["## Cost of every rung", "",
          "Per run, as it ran (a run reused from the profile lasts the profile's whole leakage duration).", "",
          "| scale | disks | runs | paper s run | CPU s per run | particle-steps per run |",
          "|---|---|---|---|---|---|"]
    for s in sorted({r["scale"] for r in runs}, reverse=True):
        rr = [r for r in runs if r["scale"] == s]
        cpu = [r["cpu_seconds"] for r in rr if math.isfinite(r.get("cpu_seconds", math.nan))]
        ps = [r["particle_steps"] for r in rr if math.isfinite(r.get("particle_steps", math.nan))]
        nd = [r["n_particles_initial"] for r in rr if math.isfinite(r.get("n_particles_initial", math.nan))]
        span = np.mean([r["t_end"] * s ** BEVERLOO_EXPONENT for r in rr])
        L.append(f"| {rung_label(s)} | {int(np.median(nd)):,} | {len(rr)} | {span:.0f} | "
                 f"{(f'{np.mean(cpu):,.0f}' if cpu else '-')} | {(f'{np.mean(ps):.3g}' if ps else '-')} |"
                 if nd else f"| {rung_label(s)} | - | {len(rr)} | {span:.0f} | - | - |")
    L += ["", "## The time law", "",
          "t_scaled = c * s^-alpha at fixed eroded mass, settlement (25, 50, 75, 100 % of the median at the "
          "horizons) and at the own horizon; least squares on log t, one intercept per level; +- one standard "
          "error.", "", "| from | alpha | +- | points |", "|---|---|---|---|"]
    for q, (a, se, n) in summary["law"].items():
        L.append(f"| {q} | {a:.2f} | {se:.2f} | {n} |" if math.isfinite(a) else f"| {q} | - | - | {n} |")
    a, se, _ = summary["law"]["all"]
    if math.isfinite(a):
        z = (a - BEVERLOO_EXPONENT) / se if math.isfinite(se) and se > 0 else math.nan
        L += ["", f"Beverloo's exponent is {BEVERLOO_EXPONENT}; the fit gives {a:.2f} +- {se:.2f} "
                  f"({'within' if math.isfinite(z) and abs(z) <= 2 else 'outside'} two standard errors)."]
    L += ["", "### Whole curves collapsed", "",
          "The exponent that makes the rungs' mean curves in paper time (scaled time x s^alpha) agree best: "
          "alpha from 1 to 2 in steps of 0.01 minimising the mean variance between rung means over a common "
          "window, over the curve's squared mean; +- the standard deviation of the fit over a bootstrap of each "
          "rung's packings (leakdem.studies.time_law). 'spread' is that measure at the fitted alpha and at 1.5.", "",
          "| rungs | from | alpha | +- | window (paper s) | spread at alpha | spread at 1.5 | 1.5 within 2 +-? |",
          "|---|---|---|---|---|---|---|---|"]
    for subset, fits in summary.get("collapse", {}).items():
        for label, f in fits.items():
            if not math.isfinite(f["alpha"]):
                L.append(f"| {subset} | {label} | - | - | - | - | - | - |")
                continue
            ok = abs(f["alpha"] - BEVERLOO_EXPONENT) <= 2 * f["se"] if math.isfinite(f["se"]) else None
            L.append(f"| {subset} ({', '.join(format(s, 'g') for s in f['rungs'])}) | {label} | {f['alpha']:.2f} | "
                     f"{f['se']:.2f} | {f['window_s']:.1f} | {f['spread_at'][format(f['alpha'], 'g')]:.4f} | "
                     f"{f['spread_at']['1.5']:.4f} | {'-' if ok is None else ('yes' if ok else 'no')} |")
    L += ["", "## Carried to scale 1 (matched state)", "",
          "A line in s through the finest three rungs, read at s = 1 (first-order Richardson); uncertainty: the "
          "rung means' standard errors (half-range / sqrt(runs); a rung of one run takes the median spread of the "
          "others) through the weighted line, with the scatter of the means about the line. The profile scale's "
          "deviation from it is its discretisation error (discretisation.csv); 'within' when that deviation is "
          "inside the profile rung's own spread plus the extrapolation's uncertainty.", "",
          f"| quantity | scale {summary['profile_scale']:g} | finest rungs | at scale 1 | +- | profile error | "
          "within the noise? |", "|---|---|---|---|---|---|---|"]
    near = min(own, key=lambda s: abs(s - summary["profile_scale"])) if own else None
    for q, e in summary["extrapolated"].items():
        unit = QUANTITIES[q][1]
        L.append(f"| {QUANTITIES[q][2]} | {_fmt(own[near][q][0], unit) if near is not None else '-'} | "
                 f"{', '.join(format(s, 'g') for s in e['rungs'])} | {_fmt(e['value'], unit)} | "
                 f"{_fmt(e['u'], unit)} | {_pct(summary['profile_error'][q])} | {_within(own, near, e, q)} |")
    h1 = summary["extrapolated"]["horizon"]
    if math.isfinite(paper_step_seconds):
        L += ["", "## The paper's 3e6 steps at scale 1", "",
              f"3e6 paper-style steps at scale 1 are {paper_step_seconds:.1f} s; the calibrated horizon carried "
              f"to scale 1 is {_fmt(h1['value'], 's')} +- {_fmt(h1['u'], 's')} of paper time."]
    return "\n".join(L) + "\n"


def _within(own, near, e, q) -> str:
    if near is None or not math.isfinite(e["value"]) or not math.isfinite(e["u"]):
        return "-"
    m, spread, _ = own[near][q]
    tol = e["u"] + (0.5 * spread * abs(m) if math.isfinite(spread) else 0.0)
    return "yes" if abs(m - e["value"]) <= tol else "no"


def _plot(runs, summary, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    exps = [("Beverloo, s^1.5", BEVERLOO_EXPONENT)]
    fine = list(summary.get("collapse", {}).values())[-1:] or [{}]
    a_fit = fine[0].get("both", {}).get("alpha", math.nan)
    if math.isfinite(a_fit):
        exps.append((f"collapse fit (finest rungs), s^{a_fit:.2f}", a_fit))
    fig, axes = plt.subplots(2, len(exps) + 1, figsize=(5.5 * (len(exps) + 1), 7), squeeze=False)
    scales = sorted({r["scale"] for r in runs})
    cmap = plt.get_cmap("viridis")
    colour = {s: cmap(k / max(len(scales) - 1, 1)) for k, s in enumerate(scales)}
    for col, (label, a) in enumerate(exps):
        for row, (q, unit, ylab) in enumerate((("removed_mass", 1.0, "eroded mass (kg/m)"),
                                               ("max_settlement", 1.0, "max settlement (m)"))):
            ax = axes[row, col]
            seen = set()
            for r in runs:
                if r["jammed"]:
                    continue
                t = r["curves"]["t"] * r["scale"] ** a
                ax.plot(t, r["curves"][q] * unit, color=colour[r["scale"]], lw=1,
                        label=None if r["scale"] in seen else f"scale {r['scale']:g}")
                seen.add(r["scale"])
            ax.set_xlabel(f"paper time (s): scaled time x {label}")
            ax.set_ylabel(ylab)
            if row == 0:
                ax.set_title(label)
                ax.legend(fontsize=7)
    # The collapse measure against alpha: where each quantity's curves agree best.
    for row, label in enumerate(("eroded mass", "settlement")):
        ax = axes[row, len(exps)]
        for subset, fits in summary.get("collapse", {}).items():
            f = fits.get(label, {})
            if f.get("spread"):
                ax.semilogy(f["alphas"], f["spread"], lw=1.2, label=f"{subset}: {f['alpha']:.2f} +- {f['se']:.2f}")
        ax.axvline(BEVERLOO_EXPONENT, color="k", lw=0.8, ls=":")
        ax.set_xlabel("alpha (paper time = scaled time x s^alpha)")
        ax.set_ylabel(f"spread between rungs, {label}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, 110)
    plt.close(fig)


# ---------------------------------------------------------------------------- CLI
def add_ladder_parser(sub) -> None:
    from ..helpformat import HelpFormatter
    c = sub.add_parser(
        "ladder", help="tabulate the particle-size ladder from its case artefacts",
        formatter_class=HelpFormatter,
        description="The particle-size ladder (workflow target `ladder`): every run read at its own calibrated "
                    "horizon and at a matched paper time, the time law's exponent fitted, every result carried "
                    "to scale 1, the baseline's claims judged on every rung. Writes ladder.csv, ladder.md, "
                    "ladder.png, ladder_claims.md, ladder.json and discretisation.csv.")
    add_study_arguments(c, "s2-r0", "ladder.csv, ladder.md, ladder.png, ladder_claims.md and discretisation.csv")
    c.add_argument("--calibration", type=Path, help="the calibration artefact (the claims' model friction angle)")
    c.set_defaults(func=cmd_ladder)


def cmd_ladder(args) -> int:
    import yaml
    from ..config import RunConfig, paper_timestep
    config = yaml.safe_load(args.config.read_text())
    lad = LadderConfig.from_dict(config.get("ladder"))
    plan = plan_ladder(config, lad)
    paths = parse_runs(args.run, plan)
    if len({plan[n].value for n in paths}) < 3:
        raise ConfigError("--run", sorted(paths), "runs of at least three rungs")
    bench = args.benchmark_dir
    runs = [read_ladder_run(p, plan[n].value, bench / f"case_{n}.tsv" if bench else None) for n, p in paths.items()]
    profile_scale = float(config["particles"]["particle_scale"])
    summary = summarise_ladder(runs, profile_scale)
    cfg1 = copy.deepcopy(config)
    cfg1["particles"] = dict(cfg1["particles"], particle_scale=1.0)
    run1 = RunConfig.from_dict({k: v for k, v in cfg1.items() if k in RunConfig.SECTIONS})
    step_s = float(config["leakage"]["paper_steps"]) * paper_timestep(run1.scene)
    write_ladder(runs, summary, args.out_dir, profile=config.get("profile", ""), paper_step_seconds=step_s, lad=lad)
    from .ladder_claims import claims_by_rung, write_ladder_claims
    by_scale, configs = {}, {}
    for n, p in paths.items():
        by_scale.setdefault(plan[n].value, []).append(p)
        configs.setdefault(plan[n].value, plan[n].config)
    write_ladder_claims(claims_by_rung(by_scale, configs, args.calibration), summary, Path(args.out_dir) / "ladder_claims.md",
                        profile_scale)
    (Path(args.out_dir) / "ladder.json").write_text(json.dumps(
        {"t_paper": summary["t_paper"], "law": summary["law"],
         "collapse": {k: {q: {x: f[x] for x in ("alpha", "se", "window_s", "rungs", "n_runs", "spread_at")}
                          for q, f in v.items()} for k, v in summary["collapse"].items()},
         "extrapolated": {q: {k: v for k, v in e.items()} for q, e in summary["extrapolated"].items()},
         "profile_error": summary["profile_error"], "paper_3e6_steps_s": step_s}, indent=1, default=float))
    return 0
