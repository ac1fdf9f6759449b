"""Figures 4 and 5: the model (the bed's disks, the pipe and the box) and the direct-shear
stress-displacement curves, which ``leakdem.report.shear_plot`` draws from the shear
artefact.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..study import Missing, Study
from .common import TITLES, _box_axes, _plt, _write, disks, draw_pipe


# ---- Figure 4: the model -------------------------------------------------------------
def fig_model(study: Study, path):
    plt = _plt()
    geom = study.geometry()
    d = study.bed_data("particles/x", "particles/z", "particles/r", "particles/layer")
    fig, ax = plt.subplots(figsize=(8, 4.6))
    layer = d["particles/layer"].astype(float)
    coll = disks(ax, d["particles/x"], d["particles/z"], d["particles/r"], layer % 2 + 0.3 * (layer % 3),
                 cmap="Set2")
    coll.set_clim(0, 2)
    draw_pipe(ax, geom)
    _box_axes(ax, geom)
    n = d["particles/x"].size
    scale = d["attrs"].get("particle_scale", math.nan)
    ax.set_title(f"{TITLES['fig04_model']}: {n} disks, particle_scale {scale:g}; colours mark layers only")
    rp = 0.5 * geom["pipe_diameter"]
    ax.annotate(f"pipe D = {geom['pipe_diameter']:g} m\ncrown {geom['height'] - geom['pipe_z'] - rp:g} m below the surface",
                (geom["pipe_x"] + rp, geom["pipe_z"]), xytext=(geom["pipe_x"] + 3 * rp, 0.4 * geom["pipe_z"]),
                arrowprops={"arrowstyle": "->"}, fontsize=8)
    return _write(fig, path)


# ---- Figure 5: direct shear (drawn by shear_plot) -----------------------------------
def fig_shear(study: Study, path):
    if study.shear is None or not study.shear.exists():
        raise Missing("no shear artefact")
    try:
        from ..shear_plot import plot_shear
    except ImportError as exc:
        raise Missing(f"leakdem.report.shear_plot is not available ({exc})") from None
    import matplotlib
    with matplotlib.rc_context({"figure.constrained_layout.use": False}):  # it lays out itself
        plot_shear(study.shear, path)
    return Path(path)
