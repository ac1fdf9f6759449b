"""Figures 12-15: the defect-size series (the cases of Table 3 by opening width at one
groundwater level): the peak downward particle displacement and the domain peak vertical
stress over time, the surface settlement at the horizon, and the contact retention.
"""
from __future__ import annotations

import math

import numpy as np

from .common import TITLES, _eval_time, _fabric_bars, _need, _plt, _time_series, _write, gwl_label, w_label


def fig_peak_displacement_by_W(study, path):
    runs = _need(study.w_series(), "Figure 12")
    return _time_series(study, path, runs, "peak_disp", "peak downward particle displacement (m)", 1.0,
                        f"{TITLES['fig12_peak_displacement_by_W']} ({gwl_label(runs[0])})", w_label)


def fig_peak_stress_by_W(study, path):
    runs = _need(study.w_series(), "Figure 14")
    return _time_series(study, path, runs, "peak_szz", "domain peak vertical stress (kPa)", 1e-3,
                        f"{TITLES['fig14_peak_stress_by_W']} ({gwl_label(runs[0])})", w_label)



def fig_settlement_by_W(study, path):
    plt = _plt()
    runs = _need(study.w_series(), "Figure 13")
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    t_end = _eval_time(study, runs[0])
    for r in runs:
        x, h, h0 = r.surface_at(t_end)
        s = h0 - h
        ax.plot(x, s, label=f"{r.label}: {w_label(r)}, max {np.nanmax(s):.3g} m")
    ax.invert_yaxis()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("surface settlement s (m, downward +)")
    ax.grid(alpha=0.3)
    ax.legend()
    dt = runs[0].paper_dt
    ax.set_title(f"{TITLES['fig13_settlement_by_W']}: t = {t_end:.3g} s"
                 + (f" ({t_end / dt:.3g} paper steps)" if dt and math.isfinite(dt) else ""))
    return _write(fig, path)


def fig_fabric_by_W(study, path):
    runs = _need(study.w_series(), "Figure 15")
    return _fabric_bars(study, path, runs, "opening width W at the paper's scale (cm)",
                        [100 * r.W for r in runs], [f"{100 * r.W:.0f}" for r in runs],
                        f"{TITLES['fig15_fabric_by_W']} ({gwl_label(runs[0])})")
