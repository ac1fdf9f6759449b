"""The speed/accuracy trade: one knob at a time against its finest setting.

The study reruns one case (the baseline, case 2 of Table 3) with every knob that buys
speed set to each of a few values while the others keep the profile's values:

* ``particle_scale``   disk size (the bed is regenerated; openings, mesh cells and,
  with Beverloo time scaling, the duration follow the particles),
* ``timestep_safety``  fraction of the critical step of the leakage stage; the run starts
  from the profile's bed, since a bed regenerated with another step is another packing
  (measured: one such packing jams the opening of case 2 for good, at any step),
* ``coupling_interval`` DEM steps between seepage solves,
* ``mesh_factor``      multiplies both fluid-cell sizes (``seepage.cell_far_diameters``
  and ``seepage.cell_defect_diameters``),
* ``kernel_diameters`` width of the porosity kernel (``seepage.kernel_diameters``), run
  only when the profile's ``seepage.porosity_method`` is ``kernel``; the kernel is a
  physical length, so the ``mesh_factor`` runs refine the fluid mesh at a fixed kernel,
* ``stress_cell``      Love-Weber averaging cell (m); changes the measurement only,

plus ``replicates`` independent realisations of the baseline whose spread is the noise
floor: a deviation smaller than the spread is not an error of the knob. A replicate whose
opening jammed at once (``Run.opening_jammed``) is the scene's other outcome, not noise of
the flowing one: it is reported and kept out of the noise floor.

Every run is read at one time, the study's horizon: the median of the calibrated horizons
(smoothed domain peak stress 13.2 % below its surge, the claims' rule) of the baseline's
flowing realisations. Each run's own calibrated horizon is a result of its own: read at it,
every result would carry the horizon's own scatter between realisations (26 % in the
default study), which would swamp the knobs' effects.
``duration_fraction`` runs every variant for that fraction of its own leakage duration,
enough to pass the horizon with a margin at a fraction of the cost.

Each knob's reference is its finest value (smallest scale, step, interval, cell). For
every run the study reports its cost (wall seconds, particle-steps, peak memory) and the
relative deviation of max settlement, pit width, removed mass, domain peak vertical
stress, the fabric retentions R_H, R_V and the horizon from the reference.
"""
from __future__ import annotations

import copy
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import h5py
import numpy as np

from ..config import section_from_dict
from ..errors import ConfigError
from ..io import save_figure

__all__ = ["ConvergenceConfig", "Variant", "plan_variants", "read_run", "summarise", "write_outputs",
           "METRICS", "RESULTS", "KNOBS"]

# Knob -> (config section, key); mesh_factor scales two keys (below).
KNOBS = {
    "particle_scale": ("particles", "particle_scale"),
    "timestep_safety": ("dem", "timestep_safety"),
    "coupling_interval": ("seepage", "coupling_interval"),
    "mesh_factor": ("seepage", None),
    "kernel_diameters": ("seepage", "kernel_diameters"),
    "stress_cell": ("leakage", "stress_cell"),
}
MESH_KEYS = ("cell_far_diameters", "cell_defect_diameters")
# Knobs whose runs need a bed of their own (the disks differ). A timestep variant starts
# from the profile's equilibrium bed, so the knob is not confounded with the packing.
SCENE_KNOBS = ("particle_scale",)
COST = ("wall_seconds", "cpu_seconds", "particle_steps", "peak_rss_mb")
# Result -> (series name, unit, label)
METRICS = {
    "max_settlement": ("max_settlement", "m", "max settlement"),
    "pit_width": ("pit_width", "m", "pit width"),
    "removed_mass": ("removed_mass", "kg/m", "removed mass"),
    "peak_szz": ("peak_szz", "Pa", "domain peak vertical stress"),
    "R_H": ("R_H", "1", "R_H"),
    "R_V": ("R_V", "1", "R_V"),
}
# The results compared: the series above at the evaluation time, and the time itself.
RESULTS = {**METRICS, "horizon_s": (None, "s", "calibrated horizon")}
LOST_PERCENT = 1000.0  # where the figure draws a result a run lost (its reference has it)


@dataclass(frozen=True)
class ConvergenceConfig:
    """Settings of the convergence study (``snakemake -j2 convergence``).

    case : name of the case to vary (a key of ``cases``); particle_scale : disk-size
    multipliers (-); timestep_safety : fractions of the critical step (-);
    coupling_interval : DEM steps between seepage solves; mesh_factor : multipliers of
    both fluid-cell sizes (-); kernel_diameters : porosity-kernel widths (mean diameters;
    run only with ``seepage.porosity_method: kernel``); stress_cell : Love-Weber cell
    sizes (m); replicates : realisations of the baseline (>= 2) giving the noise floor; tolerance : the accepted
    relative deviation from the finest setting (-); duration_fraction : fraction of each
    variant's own leakage duration that it runs (-; 1: the whole duration).
    A knob given as ``[]`` is left out of the study.
    """

    case: str = "2"
    particle_scale: tuple = (5.0, 4.0, 3.0, 2.5)
    timestep_safety: tuple = (0.8, 0.5, 0.3)
    coupling_interval: tuple = (400, 100, 25)
    mesh_factor: tuple = (1.0, 0.5)
    kernel_diameters: tuple = (2.0, 4.0, 8.0)
    stress_cell: tuple = (0.4, 0.2)
    replicates: int = 3
    tolerance: float = 0.10
    duration_fraction: float = 1.0

    def __post_init__(self):
        limits = {"particle_scale": (0.0, math.inf, "disk-size multipliers > 0"),
                  "timestep_safety": (0.0, 1.0, "fractions of the critical step in (0, 1]"),
                  "coupling_interval": (0.0, math.inf, "whole numbers of steps >= 1"),
                  "mesh_factor": (0.0, math.inf, "cell-size multipliers > 0"),
                  "kernel_diameters": (0.0, math.inf, "kernel widths > 0 mean diameters"),
                  "stress_cell": (0.0, math.inf, "cell sizes > 0 m")}
        for knob, (lo, hi, allowed) in limits.items():
            values = getattr(self, knob)
            key = f"convergence.{knob}"
            if not isinstance(values, (tuple, list)) or len(values) == 1:
                raise ConfigError(key, values, f"a list of at least two values ({allowed}), or [] to leave the knob out")
            for v in values:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not (lo < v <= hi):
                    raise ConfigError(key, list(values), allowed)
                if knob == "coupling_interval" and (not float(v).is_integer() or v < 1):
                    raise ConfigError(key, list(values), allowed)
            if len(set(values)) != len(values):
                raise ConfigError(key, list(values), "distinct values")
        if not self.replicates >= 2:
            raise ConfigError("convergence.replicates", self.replicates,
                              "at least 2 realisations of the baseline (their spread is the noise floor)")
        if not 0.0 < self.tolerance < 1.0:
            raise ConfigError("convergence.tolerance", self.tolerance, "a fraction in (0, 1)")
        if isinstance(self.duration_fraction, bool) or not 0.0 < self.duration_fraction <= 1.0:
            raise ConfigError("convergence.duration_fraction", self.duration_fraction, "a fraction in (0, 1]")

    @classmethod
    def from_dict(cls, data) -> "ConvergenceConfig":
        data = dict(data or {})
        if "case" in data and not isinstance(data["case"], str):
            data["case"] = str(data["case"])  # YAML may give 2 for "2"
        return section_from_dict(cls, data, "convergence")

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _label(v) -> str:
    return format(float(v), "g")


@dataclass
class Variant:
    """One run of the study: its name, knob and value, full config and replicate."""

    name: str
    knob: str            # "base", a knob name or "replicate"
    value: float
    config: dict
    replicate: int = 0
    own_bed: bool = False

    @property
    def settings(self) -> str:
        """What its result depends on, as sorted JSON (the workflow's rerun trigger)."""
        # The studies' own sections set each run's keys (duration, scale, seed), not its result.
        c = {k: v for k, v in self.config.items() if k not in ("convergence", "sweep", "ladder", "description",
                                                                  "profile", "shear")}
        c["replicate"] = self.replicate
        return json.dumps(c, sort_keys=True)


def _baseline_value(config: dict, knob: str) -> float:
    section, key = KNOBS[knob]
    if knob == "mesh_factor":
        return 1.0
    return config[section][key]


def _studied(config: dict, knob: str, conv: "ConvergenceConfig | None" = None) -> bool:
    """Whether the knob is part of the study: listed with values (``[]`` leaves it out) and
    changing anything in this profile (the kernel width only acts with the kernel porosity)."""
    if conv is not None and not getattr(conv, knob):
        return False
    if knob == "kernel_diameters":
        return config["seepage"].get("porosity_method") == "kernel"
    return True


def plan_variants(config: dict, conv: ConvergenceConfig) -> dict[str, Variant]:
    """Every run of the study, by name; a value equal to the profile's is the baseline run.

    ``config`` is the profile's complete (validated, defaults filled) config mapping."""
    if conv.case not in config["cases"]:
        raise ConfigError("convergence.case", conv.case, f"one of the configured cases {sorted(config['cases'])}")
    if config["cases"][conv.case]["gwl"] <= 0:
        raise ConfigError("convergence.case", conv.case,
                          "a case with water (gwl > 0), so that coupling interval and mesh size matter")
    base_cfg = copy.deepcopy(config)
    # The study's realisations are its own replicates: the case's own count is not a setting of it.
    base_cfg["cases"] = {conv.case: {k: v for k, v in config["cases"][conv.case].items() if k != "replicates"}}
    base_cfg["leakage"] = dict(base_cfg["leakage"], replicates=1)
    base_cfg["sweep"] = {}  # the study runs one case; the profile's sweep is not part of it
    plan = {"base": Variant("base", "base", math.nan, base_cfg)}
    for knob in KNOBS:
        section, key = KNOBS[knob]
        if not _studied(config, knob, conv):
            continue
        base = _baseline_value(config, knob)
        for v in getattr(conv, knob):
            if math.isclose(float(v), float(base), rel_tol=1e-12):
                continue  # the baseline run itself
            cfg = copy.deepcopy(base_cfg)
            if knob == "mesh_factor":
                for k in MESH_KEYS:
                    cfg["seepage"][k] = config["seepage"][k] * float(v)
            else:
                cfg[section][key] = int(v) if knob == "coupling_interval" else float(v)
            name = f"{knob}-{_label(v)}"
            plan[name] = Variant(name, knob, float(v), cfg, own_bed=knob in SCENE_KNOBS)
    # Replicates are independent packings: each its own bed, of seed bed.seed + k.
    for k in range(1, conv.replicates):
        name = f"replicate-{k}"
        cfg = copy.deepcopy(base_cfg)
        cfg["bed"] = dict(cfg["bed"], seed=int(config["bed"]["seed"]) + k)
        plan[name] = Variant(name, "replicate", float(k), cfg, own_bed=True)
    if conv.duration_fraction < 1.0:
        from ..config import RunConfig
        for v in plan.values():
            run = RunConfig.from_dict(v.config)
            # leakage.duration is the duration before the time scaling (RunConfig.duration).
            v.config["leakage"]["duration"] = conv.duration_fraction * run.duration() * run.time_factor()
    return plan


# ---------------------------------------------------------------------------- results
def _state_at(path, t) -> dict:
    """The results at time ``t`` (s), the claims' way: series interpolated, the domain peak
    on its moving average, R_H and R_V of the whole soil domain where recorded."""
    from ..report.claims import retention, smoothed
    from ..report.study import Run
    r = Run(path)
    out = {m: r.at(name, t) for m, (name, _, _) in METRICS.items()}
    out["peak_szz"] = smoothed(r, "peak_szz", t)
    if r.has("fabric/counts_domain"):
        _, out["R_H"], out["R_V"], _ = retention(r, t)
    return out


def study_horizon(base_path) -> float:
    """The calibrated horizon (s) of the study's base run; NaN where it never falls that far."""
    from ..report.horizon import calibrated_horizon
    from ..report.study import Missing, Run
    try:
        return calibrated_horizon([Run(base_path)]).t
    except Missing:
        return math.nan


def read_run(path, benchmark=None, t=None, horizon_s=math.nan) -> dict:
    """Results at time ``t`` (default: the end of the run) and cost of one case artefact;
    ``horizon_s`` is the run's own calibrated horizon, a result of its own.

    ``benchmark``: the job's Snakemake benchmark file, whose ``cpu_time`` (s) is the cost
    least disturbed by other work on the machine; without it the CPU time is unknown."""
    path = Path(path)
    with h5py.File(path, "r") as f:
        if f.attrs.get("kind") != "leakdem-case":
            raise ConfigError("convergence artefact", str(path), "a leakdem case artefact")
        s = f["series"]
        if t is None:
            out = {m: float(s[name][-1]) for m, (name, _, _) in METRICS.items()}
        else:
            out = _state_at(path, t)
        out["t_eval"] = (float(s["t"][-1]) if "t" in s else math.nan) if t is None else float(t)
        out["horizon_s"] = float(horizon_s)
        has_log = "removed" in f
        for k in ("wall_seconds", "particle_steps", "peak_rss_mb", "steps", "dt", "duration",
                  "n_particles_initial"):
            v = f.attrs.get(k, np.nan)
            out[k] = float(v)
        rev = f.attrs.get("git_revision", "")
        out["git_revision"] = rev.decode() if isinstance(rev, bytes) else str(rev)
    from ..report.study import Run
    out["jammed"] = bool(Run(path).opening_jammed()) if has_log else False
    out["cpu_seconds"] = math.nan
    if benchmark is not None and Path(benchmark).exists():
        import pandas as pd
        b = pd.read_csv(benchmark, sep="\t")
        out["cpu_seconds"] = float(b["cpu_time"].iloc[-1])
    return out


def _rel(value, ref):
    if math.isfinite(ref) and not math.isfinite(value):
        return math.inf  # the run lost a result its reference has (e.g. no horizon found)
    if not (math.isfinite(value) and math.isfinite(ref)):
        return math.nan  # the reference has none: nothing to compare
    scale = abs(ref)
    return abs(value - ref) / scale if scale > 0 else (0.0 if value == ref else math.inf)


def summarise(plan: dict[str, Variant], runs: dict[str, dict], conv: ConvergenceConfig):
    """Table rows (one per run) with cost and deviations, and the noise floor per metric.

    Deviation of a knob's run: relative to that knob's finest run. The baseline run is
    listed once per knob (as that knob's profile value). The noise floor of a metric is
    the range of the replicates over their mean: the largest difference two realisations
    of the same settings show, against which a deviation (itself a difference of two
    runs) is compared."""
    reps = [runs["base"]] + [runs[n] for n, v in plan.items() if v.knob == "replicate"]
    # A jammed replicate is the other outcome, not noise of the flowing one.
    flowing = [r for r in reps if not r.get("jammed", False)]
    noise = {}
    for m in RESULTS:
        vals = np.array([r[m] for r in flowing], float)
        vals = vals[np.isfinite(vals)]
        if vals.size < 2:
            noise[m] = math.nan  # fewer than two flowing realisations: no noise floor
            continue
        mean = abs(float(np.mean(vals)))
        spread = float(vals.max() - vals.min())
        noise[m] = spread / mean if mean > 0 else (0.0 if spread == 0 else math.inf)
    rows = []
    base = plan["base"].config
    for knob in KNOBS:
        if not _studied(base, knob, conv):
            continue
        entries = [(n, v.value) for n, v in plan.items() if v.knob == knob]
        entries.append(("base", float(_baseline_value(base, knob))))
        entries.sort(key=lambda e: e[1])
        ref_name = entries[0][0]  # finest: the smallest value of every knob
        ref = runs[ref_name]
        for name, value in entries:
            r = runs[name]
            row = {"knob": knob, "value": value, "run": name, "reference": ref_name,
                   "is_default": name == "base"}
            row.update({k: r[k] for k in COST})
            row["jammed"] = r.get("jammed", False)
            for m in RESULTS:
                row[m] = r[m]
                row[f"dev_{m}"] = _rel(r[m], ref[m])
            rows.append(row)
    for name in [n for n, v in plan.items() if v.knob == "replicate"]:
        r = runs[name]
        row = {"knob": "replicate", "value": plan[name].value, "run": name, "reference": "base",
               "is_default": False}
        row.update({k: r[k] for k in COST})
        row["jammed"] = r.get("jammed", False)
        for m in RESULTS:
            row[m] = r[m]
            row[f"dev_{m}"] = _rel(r[m], runs["base"][m])
        rows.append(row)
    return rows, noise


def _cost(row) -> float:
    """CPU seconds where known (least disturbed by other work), else wall seconds."""
    return row["cpu_seconds"] if math.isfinite(row["cpu_seconds"]) else row["wall_seconds"]


def judged(noise, conv: ConvergenceConfig) -> list:
    """The results the tolerance can judge: those whose replicates differ by less than it.
    A result whose realisations already differ by more is not resolvable at that
    tolerance, whatever the setting."""
    return [m for m in RESULTS if noise[m] < conv.tolerance]


def _cheapest(rows):
    # By cost; on a tie the coarser value (every knob is coarser upwards).
    return min(rows, key=lambda r: (_cost(r), -r["value"])) if rows else None


def recommend(rows, noise, conv: ConvergenceConfig) -> dict:
    """Per knob: the cheapest value that keeps every judged result within the tolerance
    of the finest run, which judged results the others miss, and per result the cheapest
    value within the tolerance."""
    ms = judged(noise, conv)
    out = {}
    for knob in KNOBS:
        mine = [r for r in rows if r["knob"] == knob]
        if not mine:
            continue  # not studied in this profile
        # NaN: nothing to compare (the reference has no such result); inf: the run lost it.
        within = lambda r, m: math.isnan(r[f"dev_{m}"]) or r[f"dev_{m}"] <= conv.tolerance  # noqa: E731
        best = _cheapest([r for r in mine if all(within(r, m) for m in ms)])
        per = {m: _cheapest([r for r in mine if within(r, m)]) for m in RESULTS}
        out[knob] = {"value": best["value"] if best else None, "run": best["run"] if best else None,
                     "failing": {r["run"]: [m for m in ms if not within(r, m)]
                                 for r in mine if not all(within(r, m) for m in ms)},
                     "per_result": {m: (r["value"] if r else None) for m, r in per.items()}}
    return out


def _cell(value, dev) -> str:
    if math.isfinite(dev):
        return f"{_fmt(value)} ({100 * dev:.1f} %)"
    if dev == math.inf:
        return f"{_fmt(value)} (lost)" if not math.isfinite(value) else f"{_fmt(value)} (inf %)"
    return _fmt(value)


def _fmt(v, unit=""):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.4g}{unit}"


def write_outputs(plan, runs, conv: ConvergenceConfig, out_dir, profile: str = "", horizon_s: float = math.nan) -> dict:
    """convergence.csv (one row per run), convergence.md (tables and recommendation) and
    convergence.png (cost against deviation, one panel per result)."""
    import pandas as pd

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows, noise = summarise(plan, runs, conv)
    rec = recommend(rows, noise, conv)
    df = pd.DataFrame(rows)
    df.to_csv(out_dir / "convergence.csv", index=False)

    from ..io import run_output_header
    lines = [f"# Speed/accuracy trade{f' ({profile})' if profile else ''}", "",
             *run_output_header("snakemake -j2 convergence" + (f" (profile {profile})" if profile else ""),
                                [r.get("git_revision", "") for r in runs.values()]),
             f"Case {conv.case}; one knob varied at a time, every other setting as in the profile. "
             "Deviation: relative to the knob's finest value (marked *ref*), all results "
             + (f"at the study's horizon, t = {horizon_s:.3g} s: the median calibrated horizon (smoothed domain "
                "peak 13.2 % below its surge, the claims' rule) of the baseline's flowing realisations; each "
                "run's own calibrated horizon is listed as a result"
                if math.isfinite(horizon_s) else "at the end of the run")
             + (f", every run lasting {100 * conv.duration_fraction:.0f} % of its own leakage duration"
                if conv.duration_fraction < 1 else "")
             + f". Tolerance {100 * conv.tolerance:.0f} %. Noise floor: range over mean of the {conv.replicates} "
             "realisations of the baseline whose opening flowed (a jammed one is the other outcome, not noise); "
             "a result whose noise floor exceeds the tolerance cannot be judged at it. Cost: CPU seconds from "
             "the job's benchmark where recorded (else wall seconds).", ""]
    jammed = [r["run"] for r in rows if r.get("jammed")]
    jammed = sorted(set(jammed))
    lines += [f"Runs whose opening jammed at once: {', '.join(jammed) if jammed else 'none'}.", "",
              "| result | noise floor | judged at the tolerance |", "|---|---|---|"]
    ms = judged(noise, conv)
    lines += [f"| {RESULTS[m][2]} | {_fmt(100 * noise[m], ' %')} | {'yes' if m in ms else 'no'} |" for m in RESULTS]
    lines += [""]
    head = ("| knob | value | wall s | CPU s | particle-steps | peak MB | "
            + " | ".join(RESULTS[m][2] for m in RESULTS) + " |")
    lines += [head, "|" + "---|" * (6 + len(RESULTS))]
    for r in rows:
        tag = " (profile)" if r["is_default"] else ""
        tag += " *ref*" if r["run"] == r["reference"] else ""
        tag += " (jammed)" if r.get("jammed") else ""
        devs = " | ".join(_cell(r[m], r[f"dev_{m}"]) for m in RESULTS)
        lines.append(f"| {r['knob']} | {_fmt(r['value'])}{tag} | {r['wall_seconds']:.0f} | "
                     f"{_fmt(r['cpu_seconds'])} | {r['particle_steps']:.3g} | {r['peak_rss_mb']:.0f} | {devs} |")
    lines += ["", f"## Cheapest value within {100 * conv.tolerance:.0f} % of the finest, per result", "",
              "| knob | " + " | ".join(RESULTS[m][2] for m in RESULTS) + " |",
              "|---|" + "---|" * len(RESULTS)]
    for knob, v in rec.items():
        lines.append(f"| {knob} | " + " | ".join(_fmt(v["per_result"][m]) for m in RESULTS) + " |")
    lines += ["", "## Cheapest value keeping every judged result within the tolerance", ""]
    for knob, v in rec.items():
        fails = "; ".join(f"{run}: {', '.join(x)}" for run, x in v["failing"].items()) or "none"
        lines.append(f"- {knob}: {_fmt(v['value'])} (runs outside: {fails})")
    (out_dir / "convergence.md").write_text("\n".join(lines) + "\n")

    _plot(df, noise, conv, out_dir / "convergence.png")
    return {"rows": rows, "noise": noise, "recommendation": rec}


def _plot(df, noise, conv, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(2, 4, figsize=(15, 7), sharex=True)
    markers = dict(zip(list(KNOBS) + ["replicate"], "osD^v<>x"))
    for ax in axes.flat[len(RESULTS):]:
        ax.axis("off")
    for ax, m in zip(axes.flat, RESULTS):
        for knob, grp in df.groupby("knob", sort=False):
            dev = 100 * grp[f"dev_{m}"].to_numpy(float)
            dev[np.isinf(dev)] = LOST_PERCENT  # a result the run lost: drawn at the top
            ax.scatter([_cost(r) for _, r in grp.iterrows()], np.clip(dev, 0.05, None), marker=markers.get(knob, "o"),
                       label=knob, s=30)
        ax.axhline(100 * conv.tolerance, color="k", lw=0.8, ls="--")
        if math.isfinite(noise[m]):
            ax.axhspan(0.05, max(100 * noise[m], 0.05), color="0.85", zorder=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        # Costs span one to two decades: labelled minor ticks would run into each other.
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_title(RESULTS[m][2])
        ax.set_ylabel("deviation from finest (%)")
    for ax in axes[1]:
        ax.set_xlabel("cost of the run (CPU s, one core)")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"Cost against error (dashed: {100 * conv.tolerance:.0f} % tolerance; grey: replicate spread; "
                 f"a result the run lost at {LOST_PERCENT:g} %)")
    fig.tight_layout()
    save_figure(fig, path, 120)
    plt.close(fig)


# ---------------------------------------------------------------------------- CLI
def add_convergence_parser(sub) -> None:
    from ..helpformat import HelpFormatter
    c = sub.add_parser(
        "convergence", help="tabulate and plot the speed/accuracy study from its case artefacts",
        formatter_class=HelpFormatter,
        description="The speed/accuracy study (workflow target `convergence`): compare the "
                    "results of every run at the study's horizon (maximum settlement m, removed mass kg/m, peak "
                    "vertical stress Pa, contact retention R_H and R_V) with the run at each knob's "
                    "finest value, and the baseline's replicates for the noise floor. Writes "
                    "convergence.csv (every number, SI units), convergence.md (the tables, "
                    "deviations in %) and convergence.png (CPU seconds against deviation). The runs "
                    "expected are planned from the config's 'convergence' section; every one must "
                    "be given with --run.")
    add_study_arguments(c, "particle_scale-2", "convergence.csv, convergence.md and convergence.png")
    c.set_defaults(func=cmd_convergence)


def add_study_arguments(c, example: str, outputs: str) -> None:
    """The options every study's command takes: the config, its runs, where its outputs go
    and the runs' benchmark files."""
    c.add_argument("--config", required=True, type=Path,
                   help="the profile's effective config (YAML; results/<profile>/config.yaml)")
    c.add_argument("--run", action="append", default=[], metavar="NAME=ARTEFACT",
                   help=f"one run of the study (name as planned, e.g. {example}) and its case "
                        "artefact (.h5); repeat for every run")
    c.add_argument("--out-dir", required=True, type=Path, help=f"where {outputs} go")
    c.add_argument("--benchmark-dir", type=Path,
                   help="Snakemake benchmark files case_NAME.tsv, for the CPU seconds of each run "
                        "(without it the CPU column is empty)")


def parse_runs(items, plan) -> dict:
    """``{name: artefact}`` from the ``--run NAME=ARTEFACT`` options of a study's command;
    a name the plan does not have is refused by the option."""
    paths = {}
    for item in items:
        name, sep, path = item.partition("=")
        if not sep or name not in plan:
            raise ConfigError("--run", item, f"NAME=ARTEFACT with NAME one of {sorted(plan)}")
        paths[name] = path
    return paths


def cmd_convergence(args) -> int:
    import yaml

    config = yaml.safe_load(args.config.read_text())
    conv = ConvergenceConfig.from_dict(config.get("convergence"))
    plan = plan_variants(config, conv)
    paths = parse_runs(args.run, plan)
    missing = sorted(set(plan) - set(paths))
    if missing:
        raise ConfigError("--run", sorted(paths), f"every planned run; missing {missing}")
    bench = args.benchmark_dir
    # Every run is read at the study's horizon: the median of the baseline realisations'
    # calibrated horizons (a jammed one has none); the end of the runs without any. Each
    # run's own horizon is a result.
    own = {n: study_horizon(p) for n, p in paths.items()}
    reps = [own["base"]] + [own[n] for n, v in plan.items() if v.knob == "replicate"]
    reps = [t for t in reps if math.isfinite(t)]
    t_ref = float(np.median(reps)) if reps else math.nan
    t = t_ref if math.isfinite(t_ref) else None
    runs = {n: read_run(p, bench / f"case_{n}.tsv" if bench else None, t=t, horizon_s=own[n])
            for n, p in paths.items()}
    write_outputs(plan, runs, conv, args.out_dir, profile=config.get("profile", ""), horizon_s=t_ref)
    return 0
