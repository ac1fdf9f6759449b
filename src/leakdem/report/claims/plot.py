"""claims_vs_horizon.png: each claim's value, with its uncertainty, against the reading time."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from ...io import save_figure
from ..horizon import DEFAULT_PEAK_RULE, Horizon, horizons
from ..study import Missing, Study
from .core import FRAGILITY, Evaluation
from .registry import CLAIMS, TIMELESS, judge
from .uncertainty import Discretisation

# What each claim's plotted value is (the Verdict's ``value``; the dashed line its ``paper``).
VALUE_LABELS = {"C2": "packings with three stages (-)", "C4": "packings with the concave pattern (-)",
                "C5": "shoulder peak at the horizon, mean (Pa)", "C5z": "shoulder peak's z at the horizon, mean (m)",
                "C6": "R_V - R_H, domain, mean (-)", "C7": "paired S(17) / S(13) - 1, mean (-)",
                "C8": "packings where larger W leads (-)", "C9": "paired surge change, largest vs smallest W (-)",
                "C10": "packings with the W pattern (-)", "C11": "paired S(GWL 4) / S(GWL 0) - 1, mean (-)",
                "C12": "GWL 3 m peak at the horizon, mean (Pa)", "C13": "paired R_H change GWL 4 vs 0, mean (-)",
                "C14": "finished flank angle (deg)", "H": "baseline surge, mean (Pa)"}


def plot_against_horizon(study: Study, path, n: int = 15, disc: Discretisation | None = None,
                         peak_rule: str = DEFAULT_PEAK_RULE):
    """Each claim's measured value +- its uncertainty against the evaluation time, from a
    quarter to twice the calibrated horizon (capped at the run's end), the paper's value
    dashed; vertical lines at the calibrated horizon, the fragility window and the
    paper-steps horizon."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hs = {h.name: h for h in horizons(study, peak_rule)}
    if "calibrated" not in hs:
        raise Missing("no calibrated horizon")
    t_h = hs["calibrated"].t
    t_end = min(float(r.series("t")[-1]) for r in study.runs)
    ts = np.linspace(0.25 * t_h, min(2.0 * t_h, t_end), n)
    timed = [(fn, c) for fn, c in CLAIMS if c.id not in TIMELESS]
    vals = {c.id: [] for _, c in timed}
    us = {c.id: [] for _, c in timed}
    verdicts = {c.id: [] for _, c in timed}
    paper, last = {}, {}
    base = Evaluation(study, hs["calibrated"], disc or Discretisation(), peak_rule)
    for t in ts:
        ev = base.at(float(t))
        ev.horizon = Horizon("probe", float(t), "", [], peak_rule)
        for fn, template in timed:
            c = judge(fn, template, study, ev)
            vals[c.id].append(c.value)
            us[c.id].append(c.u)
            verdicts[c.id].append(c.verdict)
            if math.isfinite(c.paper):
                paper[c.id] = c.paper
            last[c.id] = c
    # Four panels a row at the text column's width (about 730 px) and open at full size: the
    # titles and labels are sized to read in the column.
    fig, axes = plt.subplots(4, 4, figsize=(16, 14), sharex=True)
    for ax, (_, c) in zip(axes.flat, timed):
        y = np.array(vals[c.id], float)
        u = np.array(us[c.id], float)
        ax.plot(ts / t_h, y, "k-", lw=1)
        if np.isfinite(u).any():
            ax.fill_between(ts / t_h, y - u, y + u, color="tab:blue", alpha=0.15, lw=0)
        ok = np.array([v == "reproduced" for v in verdicts[c.id]])
        nm = np.array([v == "not measurable" for v in verdicts[c.id]])
        ax.plot(ts[ok] / t_h, y[ok], "o", color="tab:green", ms=4, label="reproduced")
        ax.plot(ts[~ok & ~nm] / t_h, y[~ok & ~nm], "x", color="tab:red", ms=4, label="not reproduced")
        ax.plot(ts[nm] / t_h, y[nm], "s", mfc="none", color="tab:grey", ms=4, label="not measurable")
        if c.id in paper:
            ax.axhline(paper[c.id], color="tab:green", ls="--", lw=1)
        ax.axvline(1.0, color="tab:blue", ls="--", lw=1)
        for f in FRAGILITY:
            ax.axvline(f, color="tab:blue", ls=":", lw=0.6)
        if "paper_steps" in hs:
            ax.axvline(hs["paper_steps"].t / t_h, color="tab:orange", ls=":", lw=1)
        ax.set_title(f"{c.id}: {textwrap.shorten(c.claim, 30, placeholder='...')}", fontsize=13)
        ax.set_ylabel(VALUE_LABELS.get(c.id, ""), fontsize=11)
        ax.tick_params(labelsize=10)
        if not np.isfinite(y).any():
            why = last[c.id].ours
            ax.text(0.5, 0.5, "not measurable:\n" + why[16:90], ha="center", va="center",
                    fontsize=10, wrap=True, transform=ax.transAxes)
    for ax in axes.flat[len(timed):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=10, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("time / calibrated horizon (-)", fontsize=11)
    fig.suptitle(f"Claims against the evaluation time (calibrated t = {t_h:.3g} s, dashed; {FRAGILITY[0]:g}x and "
                 f"{FRAGILITY[1]:g}x dotted; paper steps orange); shaded: ours +- uncertainty; green dashed: the paper",
                 fontsize=13, wrap=True)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, 110)
    plt.close(fig)
    return path
