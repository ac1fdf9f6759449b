"""results/<profile>/report.md: figures, claims, cases (Table 3) and provenance."""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import h5py
import yaml

from .figures import FIGURES, TITLES
from .study import Missing, Study

__all__ = ["write_report", "read_benchmarks"]


def read_benchmarks(root) -> list[dict]:
    """Snakemake benchmark files under ``root``: ``[{'job', 's', 'max_rss_mb'}, ...]``."""
    out = []
    root = Path(root) if root else None
    if root is None or not root.exists():
        return out
    for p in sorted(root.rglob("*.tsv")):
        with open(p) as f:
            rows = list(csv.DictReader(f, delimiter="\t"))
        if not rows:
            continue
        r = rows[-1]

        def num(k):
            try:
                return float(r.get(k, "nan"))
            except (TypeError, ValueError):
                return math.nan
        out.append({"job": str(p.relative_to(root).with_suffix("")), "s": num("s"),
                    "max_rss_mb": num("max_rss"), "cpu_time": num("cpu_time")})
    return out


def _fmt(v, spec=".3g"):
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "-" if not math.isfinite(v) else format(v, spec)


def _cases_table(study: Study) -> str:
    lines = ["| case | W paper (cm) | W model (cm) | W / d | GWL (m) | artefact | particle_scale | dt (s) | "
             "paper dt (s) | duration (s) | steps | paper steps | wall time (s) |",
             "|" + "---|" * 13]
    for name, paths in study.case_paths.items():
        run = next((r for r in study.runs if name in r.names), None)
        if run is None:
            lines.append(f"| {name} | | | | | missing: {study.missing_cases.get(name, 'no artefact')} |" + " |" * 7)
            continue
        a = run.attrs
        pc = run.config().get("particles", {})
        scale = float(a.get("particle_scale", pc.get("particle_scale", math.nan)))
        d = (pc.get("r_min", 0.006) + pc.get("r_max", 0.009)) * scale
        shared = f" (shared with case {', '.join(n for n in run.names if n != name)})" if len(run.names) > 1 else ""
        reps = f", {len(paths)} replicates" if len(paths) > 1 else ""
        lines.append(
            f"| {name} | {_fmt(100 * run.W)} | {_fmt(100 * run.W_model)} | {_fmt(run.W_model / d)} | "
            f"{_fmt(run.gwl)} | `{Path(paths[0]).name}`{shared}{reps} | {_fmt(scale)} | {_fmt(a.get('dt'))} | "
            f"{_fmt(a.get('paper_dt'))} | {_fmt(a.get('duration'))} | {_fmt(a.get('steps'), '.0f')} | "
            f"{_fmt(a.get('paper_steps'))} | {_fmt(a.get('wall_seconds'), '.0f')} |")
    return "\n".join(lines)


def _provenance_rows(study: Study) -> list[tuple]:
    rows = []

    def add(label, path, attrs):
        rows.append((label, Path(path).name, attrs.get("seed", "-"), str(attrs.get("git_revision", "-"))[:12],
                     attrs.get("leakdem_version", "-"), _fmt(attrs.get("wall_seconds", math.nan), ".0f")))
    if study.bed is not None:
        try:
            a = study.bed_data()["attrs"]
            with_wall = dict(a)
            try:
                import h5py
                with h5py.File(study.bed, "r") as f:
                    if "report" in f and "wall_seconds" in f["report"].attrs:
                        with_wall["wall_seconds"] = float(f["report"].attrs["wall_seconds"])
            except OSError:
                pass
            add("bed", study.bed, with_wall)
        except Missing:
            pass
    if study.shear is not None:
        try:
            add("shear", study.shear, study.shear_summary()["_file"])
        except Missing:
            pass
    if study.calibration is not None and study.calibration.exists():
        try:
            with h5py.File(study.calibration, "r") as f:
                add("calibration", study.calibration, {k: (v.item() if hasattr(v, "item") else v)
                                                       for k, v in f.attrs.items()})
        except OSError:
            pass
    for r in study.runs:
        add(r.label, r.path, r.attrs)
    return rows


def _versions(study: Study) -> str:
    seen = {}
    for r in study.runs:
        v = r.attrs.get("versions")
        if v:
            seen.setdefault(v, []).append(r.label)
    if not seen:
        return "not recorded"
    out = []
    for v, who in seen.items():
        try:
            v = ", ".join(f"{k} {x}" for k, x in json.loads(v).items())
        except (json.JSONDecodeError, AttributeError):
            pass
        out.append(f"{v} ({'; '.join(who)})")
    return "\n".join(f"- {x}" for x in out)


def _calibration_section(study: Study) -> list[str]:
    """The direct-shear calibration: every trial, the chosen micro-parameters."""
    try:
        cal = study.calibration_summary()
    except Missing:
        return []
    ch = cal["chosen"]
    parts = ["## Calibration (paper Sec. 2.3)", "",
             f"Target {cal['target_deg']:g} +- {cal['tol_deg']:g} deg, knobs {', '.join(cal['knobs'])}: "
             f"{'converged' if cal['converged'] else 'NOT converged'} after {cal['n_trials']} trials; the bed and "
             f"the cases use mu = {ch['friction']:.4g}, mu_r = {ch['rolling_friction']:.4g}, "
             f"kn/ks = {ch['stiffness_ratio']:.4g} (phi = {cal['phi_deg']:.2f} deg).", "",
             "| trial | mu | mu_r | kn/ks | phi (deg) | c (kPa) | R^2 |", "|---|---|---|---|---|---|---|"]
    for i, t in enumerate(cal["trials"], 1):
        parts.append(f"| {i} | {t['friction']:.4g} | {t['rolling_friction']:.4g} | {t['stiffness_ratio']:.4g} | "
                     f"{t['phi_deg']:.2f} | {t['c_pa'] / 1e3:.2f} | {t['r2']:.4f} |")
    return parts + [""]


def write_report(study: Study, out, claims_csv=None, figures_dir=None, benchmarks_dir=None,
                 config_path=None, figure_status: dict | None = None) -> Path:
    out = Path(out)
    base = out.parent
    cfg = study.config or {}
    profile = cfg.get("profile", base.name)
    parts = [f"# leakdem reproduction of Wang et al., Water 2025, 17, 3400: profile `{profile}`", ""]
    if cfg.get("description"):
        parts += [str(cfg["description"]).strip(), ""]
    parts += ["Every number and figure below is read from this profile's artefacts "
              f"(`{base}/`). Rebuild with `snakemake -j2"
              + ("" if profile == "default" else f" --configfile config/{profile}.yaml") + "`.", ""]

    # Claims
    parts += ["## Claims (C1-C14: the paper's statements of Secs. 2.2.3-3.3 of Wang et al. 2025, listed in "
              "the README, \"The default run: what reproduced\")", ""]
    if claims_csv and Path(claims_csv).exists():
        from .claims import _md_cell
        cols = ("horizon", "t_s", "id", "claim", "paper_value", "ours", "verdict")
        with open(claims_csv) as f:
            rows = list(csv.DictReader(f))
        # Only predictions are counted; anchors and sanity checks are stated (claims.md).
        first = [r for r in rows if r.get("horizon") == rows[0].get("horizon")] if rows else []
        pred = [r for r in first if r.get("kind", "prediction") == "prediction"]
        verdicts = [r["verdict"] for r in pred]
        parts += [f"At the {first[0].get('horizon', '') if first else ''} horizon: "
                  f"{verdicts.count('reproduced')} of {len(pred)} predictions reproduced ("
                  + ", ".join(f"{verdicts.count(v)} {v}" for v in ("not reproduced", "not measurable", "not applicable"))
                  + "); anchors and sanity checks are stated, not counted.", ""]
        parts += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        parts += ["| " + " | ".join(_md_cell(r.get(k, "")) for k in cols) + " |" for r in rows]
    else:
        parts += ["The claims table was not given."]
    parts += [""]

    parts += _calibration_section(study)

    # Cases
    parts += ["## Cases (paper Table 3)", "",
              "W paper: the opening of Table 3; W model: the opening simulated (scaled with the particles "
              "when `leakage.scale_opening_with_particles`, so W / d keeps the paper's ratio); d: mean "
              "particle diameter. Cases with equal settings share one artefact.", "",
              _cases_table(study), ""]

    # Figures
    parts += ["## Figures", ""]
    fig_dir = Path(figures_dir) if figures_dir else base / "figures"
    if figure_status is None and (fig_dir / "status.json").exists():
        figure_status = json.loads((fig_dir / "status.json").read_text())
    for name in FIGURES:
        p = fig_dir / f"{name}.png"
        note = (figure_status or {}).get(name)
        if p.exists():
            parts += [f"### {TITLES[name]}", "", f"![{TITLES[name]}]({os.path.relpath(p, base)})", ""]
            if note:
                parts += [f"*Placeholder: {note}*", ""]
        else:
            parts += [f"### {TITLES[name]}", "", "*missing*", ""]

    # Provenance
    parts += ["## Provenance", ""]
    if config_path:
        parts += [f"Effective configuration: `{config_path}` (validated against "
                  "`workflow/schemas/config.schema.yaml`, defaults filled in).", ""]
    parts += ["| artefact | file | seed | git revision | leakdem | wall time (s) |", "|---|---|---|---|---|---|"]
    parts += ["| " + " | ".join(str(c) for c in row) + " |" for row in _provenance_rows(study)]
    parts += ["", "Software versions recorded by the case artefacts:", "", _versions(study), ""]
    timings = []
    for r in study.runs:
        t = r.attrs.get("timings_json")
        if t:
            try:
                timings.append(f"- {r.label}: " + ", ".join(f"{k} {_fmt(v)} s" for k, v in json.loads(t).items()))
            except (json.JSONDecodeError, AttributeError):
                pass
    if timings:
        parts += ["Time spent per part of each case (from the artefacts):", ""] + timings + [""]
    bench = read_benchmarks(benchmarks_dir)
    if bench:
        parts += ["Workflow jobs (Snakemake benchmark files):", "", "| job | wall time (s) | max RSS (MB) |",
                  "|---|---|---|"]
        parts += [f"| {b['job']} | {_fmt(b['s'], '.1f')} | {_fmt(b['max_rss_mb'], '.0f')} |" for b in bench]
        parts += ["", f"Total wall time of the jobs: {_fmt(sum(b['s'] for b in bench if math.isfinite(b['s'])), '.0f')} s.", ""]
    if cfg:
        parts += ["<details><summary>Effective configuration</summary>", "", "```yaml",
                  yaml.safe_dump(cfg, sort_keys=False).rstrip(), "```", "", "</details>", ""]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(parts))
    return out
