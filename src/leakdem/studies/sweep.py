"""The parameter-sweep table and plot (``leakdem sweep``: ``leakdem.cli.report``; workflow
target ``sweep``).

One row per sweep case and replicate, read from the case artefacts alone: the case's
opening and water level, what drained (removed mass and count), the surface (final
maximum settlement, pit width and depth, flank angle), the peak vertical stress and the
stage times, and the cost (simulated seconds, steps, wall seconds, peak memory).
"""
from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from ..io import save_figure
from ..naming import parse_case_key
from ..report.study import Missing, Run

__all__ = ["COLUMNS", "sweep_rows", "write_csv", "plot_sweep"]

# (column, unit, description); the CSV header is the column names.
COLUMNS = (
    ("case", "", "sweep case name"),
    ("key", "", "artefact key (cases with equal settings share one)"),
    ("defect_width", "m", "opening at the paper's scale"),
    ("defect_width_model", "m", "opening in the model (after particle scaling)"),
    ("gwl", "m", "groundwater level above the model bottom"),
    ("defect_angle", "deg", "where the opening is, from the crown, positive towards +x (0: crown)"),
    ("replicate", "1", "replicate index (0: unperturbed)"),
    ("removed_mass", "kg/m", "mass eroded into the pipe"),
    ("removed_count", "1", "particles eroded into the pipe"),
    ("max_settlement", "m", "final maximum surface settlement"),
    ("pit_width", "m", "final pit width at the settlement threshold"),
    ("pit_depth", "m", "final pit depth"),
    ("flank_angle", "deg", "mean final pit flank angle to the horizontal"),
    ("peak_szz", "Pa", "largest domain peak vertical stress over the run"),
    ("peak_szz_final", "Pa", "domain peak vertical stress at the end"),
    ("t_onset", "s", "first eroded particle"),
    ("t_slow", "s", "start of measurable settlement"),
    ("t_collapse", "s", "start of collapse (nan: none)"),
    ("duration", "s", "simulated leakage time"),
    ("steps", "1", "DEM steps"),
    ("n_particles", "1", "particles at the start of leakage"),
    ("wall_seconds", "s", "wall time of the case"),
    ("peak_rss_mb", "MB", "peak resident memory of the case"),
)


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _series(run: Run, name: str) -> np.ndarray:
    try:
        return run.series(name)
    except Missing:
        return np.array([])


def _key_replicate(path) -> int:
    """The replicate index from the artefact's name (W<w>_gwl<g>_r<k>.h5), else 0."""
    try:
        return parse_case_key(Path(path).stem)["replicate"]
    except ValueError:
        return 0


def row(name: str, path) -> dict:
    """The table row of one case artefact."""
    run = Run(path, [name])
    a = run.attrs
    try:
        stages = run.group_attrs("stages")
    except Missing:
        stages = {}
    try:
        pit = run.group_attrs("pit")
    except Missing:
        pit = {}
    szz = _series(run, "peak_szz")
    finite = szz[np.isfinite(szz)]

    def last(series):
        s = _series(run, series)
        return float(s[-1]) if s.size else math.nan

    def final(key):
        """The artefact's summary value, else the last sample of its series."""
        return _f(a[key]) if key in a else last(key)

    count = final("removed_count")
    return {
        "case": name, "key": Path(path).stem,
        "defect_width": run.W, "defect_width_model": run.W_model, "gwl": run.gwl, "defect_angle": run.defect_angle,
        "replicate": int(a["replicate"]) if "replicate" in a else _key_replicate(path),
        "removed_mass": final("removed_mass"),
        "removed_count": int(count) if math.isfinite(count) else count,
        "max_settlement": final("max_settlement"),
        "pit_width": last("pit_width"), "pit_depth": last("pit_depth"),
        "flank_angle": _f(pit.get("angle_mean")),
        "peak_szz": float(finite.max()) if finite.size else math.nan,
        "peak_szz_final": last("peak_szz"),
        "t_onset": _f(stages.get("t_onset")), "t_slow": _f(stages.get("t_slow")),
        "t_collapse": _f(stages.get("t_collapse")),
        "duration": _f(a.get("duration")), "steps": int(a.get("steps", 0)),
        "n_particles": int(a.get("n_particles_initial", 0)),
        "wall_seconds": _f(a.get("wall_seconds")), "peak_rss_mb": _f(a.get("peak_rss_mb")),
    }


def sweep_rows(cases: dict) -> list[dict]:
    """``cases``: ``{name: [artefact of replicate 0, 1, ...]}`` -> rows in that order."""
    return [row(name, p) for name, paths in cases.items() for p in paths]


def write_csv(rows: list[dict], path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = [c for c, _, _ in COLUMNS]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def plot_sweep(rows: list[dict], path) -> Path:
    """Final maximum settlement and eroded mass against the opening, one line per water
    level and opening position (replicates: mean, with their range as error bars)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r["gwl"], r.get("defect_angle", 0.0))][r["defect_width"]].append(r)
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.6), constrained_layout=True)
    for ax, col, label in ((axes[0], "max_settlement", "max surface settlement (m)"),
                           (axes[1], "removed_mass", "eroded mass (kg/m)")):
        for gwl in sorted(groups):
            ws = sorted(groups[gwl])
            vals = [np.array([r[col] for r in groups[gwl][w]], float) for w in ws]
            mean = np.array([np.nanmean(v) if np.isfinite(v).any() else np.nan for v in vals])
            lo = mean - np.array([np.nanmin(v) if np.isfinite(v).any() else np.nan for v in vals])
            hi = np.array([np.nanmax(v) if np.isfinite(v).any() else np.nan for v in vals]) - mean
            ax.errorbar(np.array(ws) * 100.0, mean, yerr=[lo, hi], marker="o", capsize=3,
                        label=f"GWL {gwl[0]:g} m" + (f", at {gwl[1]:g} deg" if gwl[1] else ""))
        ax.set_xlabel("defect width W at the paper's scale (cm)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    n_rep = max((len(v) for g in groups.values() for v in g.values()), default=0)
    fig.suptitle(f"Parameter sweep: {len(rows)} runs" + (f", up to {n_rep} replicates per point" if n_rep > 1 else ""),
                 fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, 120)
    plt.close(fig)
    return path
