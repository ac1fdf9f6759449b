"""Figures 9-11: the baseline's stress and fabric: the vertical stress maps at the onset and
at 1/3, 2/3 and all of the calibrated horizon, the contact rose (contacts per 5 deg bin of
the whole soil domain against those at the start of leakage), and the force chains in the
paper's window about the pipe before and after leakage.
"""
from __future__ import annotations

import numpy as np

from ..study import Missing, Study
from ... import defects
from .common import (TITLES, _box_axes, _four, _grid, _plt, _snap_title, _write, draw_pipe, gwl_label,
                     horizon_time, w_label)


def fig_stress_maps(study: Study, path):
    plt = _plt()
    from matplotlib.colors import Normalize
    run = study.baseline()
    geom = study.geometry()
    snaps = _four(run.snapshots(), horizon_time(study))
    data = [run.snapshot(s["name"], "sx", "sz", "szz") for s in snaps]
    vmax = max(float(np.nanmax(d["szz"])) for d in data) / 1e3
    norm = Normalize(0.0, vmax if vmax > 0 else 1.0)
    nr, nc = _grid(len(snaps))
    fig, axes = plt.subplots(nr, nc, figsize=(5 * nc, 2.9 * nr), squeeze=False)
    for ax, s, d in zip(axes.flat, snaps, data):
        m = ax.pcolormesh(d["sx"], d["sz"], d["szz"] / 1e3, cmap="jet", norm=norm, shading="nearest")
        draw_pipe(ax, geom, run.W_model, openings=run.defects)
        _box_axes(ax, geom)
        ax.set_title(_snap_title(s, run.paper_dt))
    for ax in list(axes.flat)[len(snaps):]:
        ax.axis("off")
    cb = fig.colorbar(m, ax=axes, shrink=0.8)
    cb.set_label("vertical stress sigma_zz (kPa, compression +)")
    fig.suptitle(f"{TITLES['fig09_stress_maps']}, {run.label} ({w_label(run)}, {gwl_label(run)})")
    return _write(fig, path)


# ---- Figure 10: contact rose ---------------------------------------------------------
def fig_contact_rose(study: Study, path):
    plt = _plt()
    run = study.baseline()
    edges = run.data("fabric/edges").astype(float)
    # The paper counts the whole soil domain (Sec. 3.3.1); older artefacts have only the
    # fabric region.
    win = "_domain" if run.has("fabric/counts_domain") else ""
    counts = np.atleast_2d(run.data(f"fabric/counts{win}")).astype(float)
    counts0 = run.data(f"fabric/counts0{win}").astype(float)
    tf = run.data("fabric/t").astype(float)
    try:
        times = [(s["t"], s) for s in _four(run.snapshots(), horizon_time(study))]
    except Missing:
        times = [(tf[i], {"name": f"{i}", "t": tf[i], "label": f"sample {i}"})
                 for i in np.unique(np.linspace(0, len(tf) - 1, 4).astype(int))]
    theta = np.radians(0.5 * (edges[1:] + edges[:-1]))
    width = np.radians(np.diff(edges))
    rmax = max(float(counts0.max()), float(counts.max()))
    fig, axes = plt.subplots(1, len(times), figsize=(3.4 * len(times), 4.4),
                             subplot_kw={"projection": "polar"}, squeeze=False)
    for ax, (t, s) in zip(axes.flat, times):
        i = int(np.argmin(np.abs(tf - t)))
        ax.bar(theta, counts[i], width=width, color="tab:blue", alpha=0.75, label="N at this time")
        ax.step(np.append(theta - width / 2, theta[-1] + width[-1] / 2), np.append(counts0, counts0[-1]),
                where="post", color="k", lw=0.8, label="N0 at the start of leakage")
        ax.set_ylim(0, 1.05 * rmax)
        ax.set_yticks(np.round(np.linspace(0, rmax, 4)[1:]))
        ax.set_rlabel_position(112.5)
        ax.tick_params(labelsize=7)
        ax.set_title(_snap_title({**s, "t": tf[i]}, run.paper_dt), fontsize=8, pad=14)
    h, lab = axes.flat[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=2)
    fig.suptitle(f"{TITLES['fig10_contact_rose']} (contacts per 5 deg bin, angle from +x), "
                 f"{run.label} ({w_label(run)}, {gwl_label(run)})")
    return _write(fig, path)


# ---- Figure 11: force chains ---------------------------------------------------------
def fig_force_chains(study: Study, path):
    plt = _plt()
    from matplotlib.collections import LineCollection
    run = study.baseline()
    geom = study.geometry()
    snaps = run.snapshots()
    pick = [snaps[0], _four(snaps, horizon_time(study))[-1]] if len(snaps) > 1 else snaps
    data = [run.snapshot(s["name"], "ci_x", "ci_z", "cj_x", "cj_z", "fn") for s in pick]
    fmax = max(float(np.max(d["fn"])) if d["fn"].size else 0.0 for d in data) or 1.0
    # The paper's window (x 1.5-6.5 m, z 0.5-3.5 m about its 1 m pipe), about this pipe.
    x0, x1, z0, z1 = defects.figure11_window(geom["width"], geom["height"], geom["pipe_x"], geom["pipe_z"],
                                             geom["pipe_diameter"])
    fig, axes = plt.subplots(1, len(pick), figsize=(5.5 * len(pick), 3.8), squeeze=False)
    for ax, s, d, tag in zip(axes.flat, pick, data, ("before", "after")):
        seg = np.stack([np.column_stack([d["ci_x"], d["ci_z"]]), np.column_stack([d["cj_x"], d["cj_z"]])], axis=1)
        fn = np.clip(d["fn"], 0, None)
        keep = fn > 0.02 * fmax
        lc = LineCollection(seg[keep], linewidths=0.2 + 3.0 * fn[keep] / fmax, colors="k")
        ax.add_collection(lc)
        draw_pipe(ax, geom, run.W_model, box=False, openings=run.defects)
        ax.set_xlim(x0, x1)
        ax.set_ylim(z0, z1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"({tag} leakage) {_snap_title(s, run.paper_dt)}")
    ax = axes.flat[0]
    for f in (0.25, 0.5, 1.0):
        ax.plot([], [], color="k", lw=0.2 + 3.0 * f, label=f"F_n = {f * fmax:.3g} N/m")
    ax.legend(loc="lower left", fontsize=7)
    fig.suptitle(f"{TITLES['fig11_force_chains']} (line width ~ normal force), "
                 f"{run.label} ({w_label(run)}, {gwl_label(run)})")
    return _write(fig, path)
