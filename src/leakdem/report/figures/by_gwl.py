"""Figures 16-18: the groundwater series (the cases of Table 3 by groundwater level at one
opening width): the pit outlines and their flank angles at the horizon, the domain peak
vertical stress over time, and the contact retention.
"""
from __future__ import annotations

import math

import numpy as np

from ... import measure as ms
from .common import (TITLES, _eval_time, _fabric_bars, _need, _plt, _time_series, _write, gwl_label, horizon_time,
                     w_label)


def fig_peak_stress_by_GWL(study, path):
    runs = _need(study.gwl_series(), "Figure 17")
    return _time_series(study, path, runs, "peak_szz", "domain peak vertical stress (kPa)", 1e-3,
                        f"{TITLES['fig17_peak_stress_by_GWL']} ({w_label(runs[0])})", gwl_label)



def fig_fabric_by_GWL(study, path):
    runs = _need(study.gwl_series(), "Figure 18")
    return _fabric_bars(study, path, runs, "groundwater level GWL (m)",
                        [r.gwl for r in runs], [f"{r.gwl:g}" for r in runs],
                        f"{TITLES['fig18_fabric_by_GWL']} ({w_label(runs[0])})")



def fig_pits_by_GWL(study, path):
    plt = _plt()
    runs = _need(study.gwl_series(), "Figure 16")
    geom = study.geometry()
    fig, axes = plt.subplots(1, len(runs), figsize=(4.2 * len(runs), 3.4), squeeze=False, sharey=True)
    t_ev = _eval_time(study, runs[0])
    for ax, r, tag in zip(axes.flat, runs, "abcdefgh"):
        x, h, h0 = r.surface_at(t_ev)
        x0 = x
        fl = ms.flank_angles(x, h, h_ref=float(np.nanmean(h0)), x_axis=r.axis(geom)[0], axis_window=0.25 * geom["width"])
        a = {"angle_left": fl.left.angle, "angle_right": fl.right.angle, "angle_mean": fl.angle_mean}
        ax.plot(x0, h0, color="0.5", ls="--", lw=1, label="initial surface")
        ax.fill_between(x, np.nanmin(h) - 0.05 * geom["height"], h, color="tan", alpha=0.6)
        ax.plot(x, h, color="k", lw=1.2, label=f"surface at t = {t_ev:.3g} s")
        ang = a.get("angle_mean", math.nan)
        ax.plot([], [], " ", label=f"flank angles {a.get('angle_left', math.nan):.1f} / "
                                   f"{a.get('angle_right', math.nan):.1f} deg")
        ax.set_xlabel("x (m)")
        ax.set_title(f"({tag}) {gwl_label(r)}; mean flank {ang:.1f} deg")
        ax.legend(loc="lower left", fontsize=7)
        ax.grid(alpha=0.3)
    axes.flat[0].set_ylabel("surface height z (m)")
    fig.suptitle(f"{TITLES['fig16_pits_by_GWL']} at the {'horizon' if math.isfinite(horizon_time(study)) else 'end'} "
                 f"({w_label(runs[0])})")
    return _write(fig, path)
