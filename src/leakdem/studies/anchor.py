"""The anchor: the ladder's case at the paper's disks, against what the ladder predicts.

The ladder carries each result to scale 1 from coarser rungs; the anchor runs the case at
``ladder.anchor_particle_scale`` (1: the paper's 146k disks, no time scaling) for
``ladder.anchor_paper_duration`` paper seconds and is the test of that carrying. At each
sampled paper time tau of the anchor, every flowing ladder run is read at its scaled time
tau / s^alpha, each rung's runs are averaged, and the rung means are carried to the
anchor's scale by the ladder's line in s through its finest three rungs
(:func:`leakdem.studies.ladder.extrapolate`, with its uncertainty). That is done for
Beverloo's alpha = 1.5 and for the exponent fitted by collapsing the curves
(:mod:`leakdem.studies.time_law`).

The prediction passes at tau when it lies within the noise floor of the anchor's value:
the range over mean of the profile scale's packings at the same paper time (the default
run's noise floor, read at tau instead of at the horizon). Where it does not, the
deviation is reported.

Two readings say what a miss is made of. The anchor against every ladder run
(:func:`envelope`): the range of the flowing runs at each paper time, and how many lie at
or above the anchor, so a miss that the line's extrapolation makes (three noisy rung means
read far outside them) stands apart from one that no run of the ladder comes near. The
onset (:func:`onset`): the paper time at which each run's eroded mass reaches a few fixed
masses, from its removal log, so a start that comes later at coarse rungs stands apart
from a rate that differs.

A run of hours may not have finished: the anchor is then read from its newest checkpoint
(the series recorded so far), and the tables say how far it got.
"""
from __future__ import annotations

import json
import math
import sys
import warnings
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..io import run_output_fields, run_output_header, save_figure
from ..report.study import Missing, Run, _attrs

__all__ = ["CheckpointRun", "open_anchor", "anchor_curves", "predict", "compare", "envelope", "onset",
           "write_anchor"]

# Quantities compared: series name or None (computed) -> (unit, label).
ANCHOR_QUANTITIES = {
    "removed_mass": ("kg/m", "eroded mass"),
    "max_settlement": ("m", "max settlement"),
    "peak_szz": ("Pa", "peak vertical stress above the pipe"),
}
# The stress peak is noisy sample to sample: both sides are smoothed over the same paper time.
PEAK_SMOOTH_PAPER_S = 0.5
# Paper times the table reports (s); the figure shows every sample.
REPORT_TIMES = (0.5, 1.0, 2.0, 3.0, 4.0)
# Eroded masses (kg/m) whose paper time of arrival the onset table gives: the first grains,
# the first ~1 % and ~5 % of a collapse's erosion (thousands of kg/m, ladder.md).
ONSET_MASSES = (10.0, 100.0, 300.0)


class CheckpointRun(Run):
    """A case's checkpoint read as a partial run: what its recorder holds so far."""

    def __init__(self, path, config: dict):
        from ..artefacts import CASE_CHECKPOINT, open_artefact
        self.path = Path(path)
        self.names, self.replicate_paths = [], []
        with open_artefact(self.path, CASE_CHECKPOINT, "checkpoint") as f:
            self.attrs = _attrs(f)
        self.attrs["config_json"] = json.dumps(config)
        self._cache = {}

    def has(self, path: str) -> bool:
        import h5py
        with h5py.File(self.path, "r") as f:
            return f"recorder/{path}" in f

    def data(self, path: str) -> np.ndarray:
        import h5py
        if path not in self._cache:
            with h5py.File(self.path, "r") as f:
                key = f"recorder/{path}"
                if key not in f:
                    raise Missing(f"{self.path.name} has no dataset /{key}")
                self._cache[path] = np.asarray(f[key][()])
        return self._cache[path]


def open_anchor(artefact, work_dir, config: dict) -> tuple[Run, bool]:
    """``(run, finished)``: the anchor's artefact when it exists, else its newest checkpoint
    in ``work_dir`` that can be read."""
    if artefact is not None and Path(artefact).exists():
        return Run(artefact), True
    ckpts = sorted(Path(work_dir).glob("checkpoint_*.h5")) if work_dir is not None else []
    for path in reversed(ckpts):
        try:
            return CheckpointRun(path, config), False
        except (ConfigError, OSError):
            continue
    raise Missing(f"the anchor has neither an artefact ({artefact}) nor a readable checkpoint in {work_dir}")


def _smooth_paper(t_paper, y):
    from ..report.horizon import smooth
    return smooth(t_paper, y, PEAK_SMOOTH_PAPER_S)


def anchor_curves(run: Run, scale: float, alpha: float) -> dict:
    """Paper time (scaled time x scale^alpha) and the compared quantities of one run."""
    from ..report.horizon import peak_series
    t = run.series("t")
    tp = t * scale ** alpha
    out = {"t": tp, "removed_mass": run.series("removed_mass"), "max_settlement": run.series("max_settlement")}
    out["peak_szz"] = _smooth_paper(tp, peak_series(run))
    return out


def predict(runs: list[dict], tau: np.ndarray, alpha: float, scale: float = 1.0) -> dict:
    """The ladder's value at paper times ``tau`` carried to ``scale``: ``{quantity:
    (value, u, rungs)}`` with arrays over tau; a rung counts at tau only where all its
    flowing runs reach tau / s^alpha."""
    from .ladder import extrapolate
    flow = [r for r in runs if not r["jammed"]]
    curves = [(r["scale"], anchor_curves(r["_run"], r["scale"], alpha), r["t_end"] * r["scale"] ** alpha)
              for r in flow]
    out = {}
    for q in ANCHOR_QUANTITIES:
        val, u = np.full(len(tau), math.nan), np.full(len(tau), math.nan)
        rungs_used = []
        for k, tk in enumerate(tau):
            stats = {}
            for s in sorted({c[0] for c in curves}):
                ys = [np.interp(tk, c[1]["t"], c[1][q]) for c in curves if c[0] == s and c[2] >= tk]
                if len(ys) == len([c for c in curves if c[0] == s]) and ys:
                    m = float(np.mean(ys))
                    spread = float(np.ptp(ys) / abs(m)) if len(ys) > 1 and m != 0 else math.nan
                    stats[s] = {q: (m, spread, len(ys))}
            e = extrapolate(stats, q) if len(stats) >= 2 else {"value": math.nan, "u": math.nan, "rungs": []}
            if math.isfinite(e["value"]) and scale != 1.0:
                e["value"] += e.get("slope", 0.0) * (scale - 1.0)
            val[k], u[k] = e["value"], e["u"]
            rungs_used.append(e["rungs"])
        out[q] = (val, u, rungs_used)
    return out


def noise_floor(runs: list[dict], tau: np.ndarray, profile_scale: float, alpha: float = 1.5) -> dict:
    """Range over mean of the profile scale's flowing packings at paper times ``tau``."""
    flow = [r for r in runs if not r["jammed"] and math.isclose(r["scale"], profile_scale)]
    curves = [anchor_curves(r["_run"], r["scale"], alpha) for r in flow]
    out = {}
    for q in ANCHOR_QUANTITIES:
        ys = np.array([np.interp(tau, c["t"], c[q]) for c in curves]) if curves else np.zeros((0, len(tau)))
        m = ys.mean(axis=0) if len(ys) else np.full(len(tau), math.nan)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[q] = np.ptp(ys, axis=0) / np.abs(m) if len(ys) > 1 else np.full(len(tau), math.nan)
    return out


def compare(anchor: Run, anchor_scale: float, runs: list[dict], profile_scale: float, alphas: dict) -> dict:
    """The anchor's curves, the ladder's predictions for each named exponent and the
    noise floor, on the anchor's own samples."""
    a = anchor_curves(anchor, anchor_scale, 1.5)  # at scale 1 the exponent does not matter
    tau = a["t"]
    keep = tau > 0
    tau = tau[keep]
    a = {k: np.asarray(v)[keep] for k, v in a.items()}
    preds = {name: predict(runs, tau, alpha, anchor_scale) for name, alpha in alphas.items()
             if math.isfinite(alpha)}
    flow = [r for r in runs if not r["jammed"]]
    return {"tau": tau, "anchor": a, "pred": preds, "alphas": alphas,
            "noise": noise_floor(runs, tau, profile_scale), "envelope": envelope(a, runs, tau),
            "onset": {"anchor": onset(anchor, anchor_scale),
                      "runs": [(r["scale"], onset(r["_run"], r["scale"])) for r in flow]}}


def envelope(anchor_curves_: dict, runs: list[dict], tau: np.ndarray, alpha: float = 1.5) -> dict:
    """The anchor against every flowing ladder run at paper times ``tau`` (each run read at
    tau / s^alpha): ``{quantity: {"lo", "hi", "n", "at_or_above", "rung_means"}}``, arrays
    over tau except ``rung_means`` (``{scale: array}``); a run counts at tau only where it
    reaches it."""
    flow = [r for r in runs if not r["jammed"]]
    curves = [(r["scale"], anchor_curves(r["_run"], r["scale"], alpha), r["t_end"] * r["scale"] ** alpha)
              for r in flow]
    out = {}
    for q in ANCHOR_QUANTITIES:
        a = np.asarray(anchor_curves_[q], float)
        ys = np.array([np.where(tau <= c[2], np.interp(tau, c[1]["t"], c[1][q]), np.nan) for c in curves]) \
            if curves else np.full((0, len(tau)), np.nan)
        reached = np.isfinite(ys)
        n = reached.sum(axis=0)
        with warnings.catch_warnings():  # a time no run (of a rung) reaches is NaN, as meant
            warnings.simplefilter("ignore", RuntimeWarning)
            lo, hi = np.nanmin(ys, axis=0, initial=np.inf), np.nanmax(ys, axis=0, initial=-np.inf)
            means = {s: np.nanmean(ys[[k for k, c in enumerate(curves) if c[0] == s]], axis=0)
                     for s in sorted({c[0] for c in curves})}
        out[q] = {"lo": np.where(n > 0, lo, np.nan), "hi": np.where(n > 0, hi, np.nan), "n": n,
                  "at_or_above": (reached & (ys >= a)).sum(axis=0), "rung_means": means}
    return out


def onset(run: Run, scale: float, alpha: float = 1.5, masses=ONSET_MASSES) -> dict:
    """Paper time (scaled x scale^alpha) at which the run's eroded mass first reaches each
    of ``masses`` (kg/m), NaN if it never does; ``"first"``: the first eroded grain. Read
    from the removal log (every eroded grain's time), or from the sampled series where
    the run has no log (a checkpoint)."""
    f = scale ** alpha
    try:
        has_log = run.has("removed/t") and run.has("removed/mass") and run.has("removed/kind")
    except (AttributeError, OSError):
        has_log = False
    if has_log:
        t, m, kind = run.data("removed/t"), run.data("removed/mass"), run.data("removed/kind")
        er = kind == 1  # eroded into the pipe (not escaped from the domain)
        order = np.argsort(t[er], kind="stable")
        t, cum = t[er][order], np.cumsum(m[er][order])
        out = {"first": float(t[0] * f) if t.size else math.nan}
        for mass in masses:
            k = int(np.searchsorted(cum, mass))
            out[mass] = float(t[k] * f) if k < t.size else math.nan
        return out
    t, cum = run.series("t") * f, run.series("removed_mass")
    out = {"first": float(t[np.argmax(cum > 0)]) if np.any(cum > 0) else math.nan}
    for mass in masses:
        out[mass] = float(t[np.argmax(cum >= mass)]) if np.any(cum >= mass) else math.nan
    return out


def _row_at(cmp, t):
    tau = cmp["tau"]
    half_sample = 0.5 * float(np.median(np.diff(tau))) if tau.size > 1 else 0.0
    if tau.size == 0 or t > tau[-1] + half_sample:
        return None
    return int(np.argmin(np.abs(tau - t)))


def _report_rows(cmp):
    """``(sample, quantity, unit, label)`` at every report time the anchor reached."""
    for t in REPORT_TIMES:
        k = _row_at(cmp, t)
        if k is not None:
            for q, (unit, label) in ANCHOR_QUANTITIES.items():
                yield k, q, unit, label


def _fmt(v, unit):
    if not math.isfinite(v):
        return "-"
    return {"Pa": f"{v / 1e3:.1f} kPa", "kg/m": f"{v:,.0f} kg/m", "m": f"{v:.3f} m"}.get(unit, f"{v:.3g}")


def write_anchor(cmp: dict, out_dir, meta: dict) -> dict:
    """anchor.md, anchor.csv and anchor.png; returns the verdict per report time."""
    import pandas as pd
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for k, t in enumerate(cmp["tau"]):
        row = {"paper_s": float(t)}
        for q in ANCHOR_QUANTITIES:
            row[f"anchor_{q}"] = float(cmp["anchor"][q][k])
            row[f"noise_{q}"] = float(cmp["noise"][q][k])
            for name, p in cmp["pred"].items():
                row[f"{name}_{q}"] = float(p[q][0][k])
                row[f"{name}_{q}_u"] = float(p[q][1][k])
            if "envelope" in cmp:
                e = cmp["envelope"][q]
                row[f"runs_min_{q}"], row[f"runs_max_{q}"] = float(e["lo"][k]), float(e["hi"][k])
                row[f"runs_n_{q}"], row[f"runs_at_or_above_{q}"] = int(e["n"][k]), int(e["at_or_above"][k])
        rows.append(row)
    prov = run_output_fields()  # every row: the date, revision and machine of this table
    pd.DataFrame([{**r, **prov} for r in rows]).to_csv(out / "anchor.csv", index=False)
    verdicts = {}
    L = ["# The anchor at the paper's disks", "",
         *run_output_header(meta.get("command", "leakdem anchor"), meta.get("revisions", ())),
         f"Case {meta['case']} at particle scale {meta['scale']:g} ({meta.get('n_particles', '-')} disks), "
         f"first packing, {'finished' if meta['finished'] else 'not finished: read from its newest checkpoint'}; "
         f"paper time reached {meta['t_reached']:.2f} s of {meta['duration']:g} s "
         f"({meta.get('steps', '-')} steps, {meta.get('cpu_note', 'cost not recorded')}).", "",
         "The ladder's prediction at each paper time: every flowing ladder run read at paper time / s^alpha, each "
         "rung averaged, a line in s through its finest three rungs read at the anchor's scale (+- its "
         "uncertainty). It passes where |anchor - prediction| is within the noise floor: the range over mean of "
         f"the scale-{meta['profile_scale']:g} packings at the same paper time. The peak is smoothed over "
         f"{PEAK_SMOOTH_PAPER_S:g} paper s on both sides.", ""]
    for name, alpha in cmp["alphas"].items():
        if name not in cmp["pred"]:
            continue
        L += [f"## Predicted with alpha = {alpha:.2f} ({name})", "",
              "| paper s | quantity | anchor | ladder's prediction | +- | deviation | noise floor | within? |",
              "|---|---|---|---|---|---|---|---|"]
        for k, q, unit, label in _report_rows(cmp):
            a = float(cmp["anchor"][q][k])
            p, u = float(cmp["pred"][name][q][0][k]), float(cmp["pred"][name][q][1][k])
            nf = float(cmp["noise"][q][k])
            dev = (a - p) / abs(p) if math.isfinite(p) and p != 0 else math.nan
            ok = (abs(dev) <= nf) if math.isfinite(dev) and math.isfinite(nf) else None
            verdicts[(name, float(cmp["tau"][k]), q)] = (a, p, u, dev, nf, ok)
            L.append(f"| {cmp['tau'][k]:.2f} | {label} | {_fmt(a, unit)} | {_fmt(p, unit)} | {_fmt(u, unit)} | "
                     f"{'-' if not math.isfinite(dev) else f'{100 * dev:+.1f} %'} | "
                     f"{'-' if not math.isfinite(nf) else f'{100 * nf:.1f} %'} | "
                     f"{'-' if ok is None else ('yes' if ok else 'no')} |")
        L.append("")
    L += _envelope_lines(cmp) + _onset_lines(cmp, meta)
    (out / "anchor.md").write_text("\n".join(L) + "\n")
    _plot(cmp, out / "anchor.png", meta)
    return verdicts


def _envelope_lines(cmp) -> list:
    """The anchor against the range of every flowing ladder run (Beverloo's time)."""
    if "envelope" not in cmp:
        return []
    env, tau = cmp["envelope"], cmp["tau"]
    L = ["## The anchor against every ladder run (alpha = 1.50)", "",
         "Every flowing run of every rung read at paper time / s^1.5, without the line: the range of the runs, "
         "how many lie at or above the anchor, and each rung's mean (finest first).", "",
         "| paper s | quantity | anchor | ladder runs, min - max | runs at or above the anchor | rung means |",
         "|---|---|---|---|---|---|"]
    for k, q, unit, label in _report_rows(cmp):
        e = env[q]
        if not e["n"][k]:
            continue
        means = ", ".join(f"{s:g}: {_fmt(float(v[k]), unit)}" for s, v in sorted(e["rung_means"].items())
                          if math.isfinite(float(v[k])))
        L.append(f"| {tau[k]:.2f} | {label} | {_fmt(float(cmp['anchor'][q][k]), unit)} | "
                 f"{_fmt(float(e['lo'][k]), unit)} - {_fmt(float(e['hi'][k]), unit)} | "
                 f"{int(e['at_or_above'][k])} of {int(e['n'][k])} | {means} |")
    L.append("")
    for q, (unit, label) in ANCHOR_QUANTITIES.items():
        e = env[q]
        seen = e["n"] > 0
        beyond = seen & (e["at_or_above"] == 0)
        below = seen & (e["at_or_above"] == e["n"])
        L.append(f"- {label}: above every run at {int(beyond.sum())} of {int(seen.sum())} samples, "
                 f"below every run at {int(below.sum())}.")
    return L + [""]


def _onset_lines(cmp, meta) -> list:
    """When each run's eroded mass reaches the onset masses, per rung and for the anchor."""
    if "onset" not in cmp:
        return []
    keys = ("first",) + ONSET_MASSES
    head = ["first grain"] + [f"{m:g} kg/m" for m in ONSET_MASSES]
    L = ["## Onset of erosion (alpha = 1.50)", "",
         "Paper time at which the eroded mass first reaches each mass (the removal log's grain times x s^1.5): "
         "a rung's mean over its flowing runs (min - max). A start that comes later on coarser rungs shows "
         "here as a shift that does not change the rate.", "",
         "| scale | runs | " + " | ".join(head) + " |", "|---|---|" + "---|" * len(head)]

    def cell(vals):
        v = [x for x in vals if math.isfinite(x)]
        if not v:
            return "-"
        return f"{np.mean(v):.2f} s" + (f" ({min(v):.2f} - {max(v):.2f})" if len(v) > 1 else "")

    for s in sorted({sc for sc, _ in cmp["onset"]["runs"]}):
        on = [o for sc, o in cmp["onset"]["runs"] if sc == s]
        L.append(f"| {s:g} | {len(on)} | " + " | ".join(cell([o[k] for o in on]) for k in keys) + " |")
    a = cmp["onset"]["anchor"]
    L.append(f"| {meta['scale']:g} (anchor) | 1 | " + " | ".join(cell([a[k]]) for k in keys) + " |")
    return L + [""]


def _plot(cmp, path, meta):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(ANCHOR_QUANTITIES), figsize=(4.6 * len(ANCHOR_QUANTITIES), 3.8))
    styles = {0: "--", 1: ":"}
    for ax, (q, (unit, label)) in zip(axes, ANCHOR_QUANTITIES.items()):
        f = 1e-3 if unit == "Pa" else 1.0
        tau = cmp["tau"]
        if "envelope" in cmp:
            e = cmp["envelope"][q]
            ax.fill_between(tau, e["lo"] * f, e["hi"] * f, color="0.85", lw=0, label="every ladder run, alpha 1.50")
        ax.plot(tau, cmp["anchor"][q] * f, "k-", lw=1.5, label=f"anchor, scale {meta['scale']:g}")
        for j, (name, p) in enumerate(cmp["pred"].items()):
            v, u = p[q][0] * f, p[q][1] * f
            ax.plot(tau, v, styles.get(j, "-"), lw=1.2, label=f"ladder, alpha {cmp['alphas'][name]:.2f}")
            ax.fill_between(tau, v - u, v + u, alpha=0.2)
        ax.set_xlabel("paper time (s)")
        ax.set_ylabel(f"{label} ({'kPa' if unit == 'Pa' else unit})")
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, 110)
    plt.close(fig)


# ---------------------------------------------------------------------------- CLI
def add_anchor_parser(sub) -> None:
    from ..helpformat import HelpFormatter
    from .convergence import add_study_arguments
    c = sub.add_parser(
        "anchor", help="compare the anchor at the paper's disks with the ladder's prediction",
        formatter_class=HelpFormatter,
        description="The anchor (workflow target `anchor`): the ladder's case at ladder.anchor_particle_scale, "
                    "against the ladder's runs carried to that scale at every paper time, with Beverloo's "
                    "exponent and the one fitted by collapsing the curves. An unfinished anchor is read from "
                    "the newest checkpoint in --anchor-work-dir. Writes anchor.md, anchor.csv and anchor.png.")
    add_study_arguments(c, "s2-r0", "anchor.md, anchor.csv and anchor.png")
    c.add_argument("--anchor", type=Path, required=True, help="the anchor's case artefact (.h5), when finished")
    c.add_argument("--anchor-work-dir", type=Path,
                   help="the anchor's work dir, whose newest checkpoint is read while the artefact does not exist")
    c.set_defaults(func=cmd_anchor)


def cmd_anchor(args) -> int:
    import yaml
    from .ladder import LadderConfig, _command, plan_anchor, plan_ladder, read_ladder_run
    from .time_law import fit_by_collapse
    config = yaml.safe_load(args.config.read_text())
    lad = LadderConfig.from_dict(config.get("ladder"))
    plan = plan_ladder(config, lad)
    (anchor_variant,) = plan_anchor(config, lad).values()
    from .convergence import parse_runs
    paths = parse_runs(args.run, plan)
    if len({plan[n].value for n in paths}) < 3:
        raise ConfigError("--run", sorted(paths), "runs of at least three rungs")
    runs = [read_ladder_run(p, plan[n].value) for n, p in paths.items()]
    profile_scale = float(config["particles"]["particle_scale"])
    anchor, finished = open_anchor(args.anchor, args.anchor_work_dir, anchor_variant.config)
    fit = fit_by_collapse(runs, max_scale=profile_scale, n_boot=0)
    cmp = compare(anchor, lad.anchor_particle_scale, runs, profile_scale,
                  {"Beverloo": 1.5, f"collapse of the rungs up to scale {profile_scale:g}": fit["alpha"]})
    t = anchor.series("t")
    meta = {"case": lad.case, "scale": lad.anchor_particle_scale, "finished": finished,
            "t_reached": float(t[-1]) * lad.anchor_particle_scale ** 1.5, "duration": lad.anchor_paper_duration,
            "profile_scale": profile_scale, "command": _command(sys.argv),
            "revisions": [anchor.attrs.get("git_revision", "")] + [r["_run"].attrs.get("git_revision", "")
                                                                   for r in runs if "_run" in r]}
    if finished:
        a = anchor.attrs
        cpu = ""
        bench = (args.benchmark_dir / f"case_{anchor_variant.name}.tsv") if args.benchmark_dir else None
        if bench is not None and bench.exists():
            import pandas as pd
            cpu_s = float(pd.read_csv(bench, sep="\t")["cpu_time"].iloc[-1])
            cpu = f"{cpu_s:,.0f} CPU s in its last attempt, "
        meta.update(n_particles=f"{int(a.get('n_particles_initial', 0)):,}", steps=f"{int(a.get('steps', 0)):,}",
                    cpu_note=cpu + f"{float(a.get('wall_seconds', math.nan)) / 60:.0f} min wall in its last attempt, "
                             f"{float(a.get('particle_steps', math.nan)):.3g} particle-steps")
    else:
        step = anchor.series("step")
        meta.update(steps=f"{int(step[-1]):,} so far")
        import h5py
        with h5py.File(anchor.path, "r") as f:
            if "state/particles/r" in f:
                meta["n_particles"] = f"{f['state/particles/r'].shape[0]:,}"
        try:
            timings = json.loads(anchor.attrs.get("timings_json", "{}"))
            wall = float(timings.get("wall_s", timings.get("wall", math.nan)))
            if math.isfinite(wall):
                meta["cpu_note"] = f"{wall / 60:.0f} min wall so far"
        except (TypeError, ValueError):
            pass
    write_anchor(cmp, args.out_dir, meta)
    return 0
