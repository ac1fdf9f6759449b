"""Figures 6 and 7: the flow field of a case with water (hydraulic head on the fluid mesh,
the seepage direction as arrows, the water table) and the baseline's vertical displacement
of the particles at the onset and at 1/3, 2/3 and all of the calibrated horizon.
"""
from __future__ import annotations

import numpy as np

from ..study import Missing, Run, Study
from .common import (TITLES, _box_axes, _four, _grid, _plt, _snap_title, _write, disks, draw_pipe, gwl_label,
                     horizon_time, w_label)


# ---- Figure 6: flow field ------------------------------------------------------------
def _water_run(study: Study) -> Run:
    b = study.baseline()
    if b.water:
        return b
    for r in study.runs:
        if r.water:
            return r
    raise Missing("no case with water (all gwl = 0)")


def fig_flow_field(study: Study, path):
    plt = _plt()
    import matplotlib.tri as mtri
    run = _water_run(study)
    geom = study.geometry()
    snaps = run.snapshots()
    # The fluid mesh lies in the snapshot itself (vertices, triangles, head, gradient) or
    # in a head/ sub-group of it.
    s, pre = None, ""
    for cand in snaps:
        for p in ("", "head/"):
            if run.has(f"snapshots/{cand['name']}/{p}vertices"):
                s, pre = cand, p
                break
        if s is not None:
            break
    if s is None:
        raise Missing(f"{run.path.name}: no snapshot has the fluid mesh (vertices, triangles, head, gradient)")
    h = run.snapshot(s["name"], *(pre + k for k in ("vertices", "triangles", "head", "gradient")))
    v, tri = h[pre + "vertices"], h[pre + "triangles"].astype(int)
    head, grad = h[pre + "head"], h[pre + "gradient"]
    T = mtri.Triangulation(v[:, 0], v[:, 1], tri)
    nodal = np.zeros(len(v))
    cnt = np.zeros(len(v))
    for k in range(3):
        np.add.at(nodal, tri[:, k], head)
        np.add.at(cnt, tri[:, k], 1)
    nodal = nodal / np.maximum(cnt, 1)
    fig, ax = plt.subplots(figsize=(8, 4.6))
    tp = ax.tripcolor(T, facecolors=head, cmap="Blues_r", shading="flat")
    ax.tricontour(T, nodal, levels=12, colors="k", linewidths=0.5)
    cb = fig.colorbar(tp, ax=ax, shrink=0.8)
    cb.set_label("hydraulic head h (m)")
    c = v[tri].mean(axis=1)
    i = grad  # the snapshot stores the hydraulic gradient i = -grad h: the seepage direction
    mag = np.hypot(i[:, 0], i[:, 1])
    step = max(1, len(c) // 500)
    sel = np.arange(0, len(c), step)
    u = i[sel] / np.maximum(mag[sel], 1e-30)[:, None]
    q = ax.quiver(c[sel, 0], c[sel, 1], u[:, 0], u[:, 1], np.log10(np.maximum(mag[sel], 1e-12)),
                  cmap="autumn_r", scale=40, width=0.002)
    cq = fig.colorbar(q, ax=ax, shrink=0.8)
    cq.set_label("log10 |hydraulic gradient i| (-)")
    draw_pipe(ax, geom, run.W_model, openings=run.defects)
    ax.axhline(run.gwl, color="b", ls="--", lw=1, label=f"water table {run.gwl:g} m")
    _box_axes(ax, geom)
    ax.legend(loc="upper right")
    ax.set_title(f"{TITLES['fig06_flow_field']}, {run.label} ({w_label(run)}, {gwl_label(run)}), "
                 f"{_snap_title(s, run.paper_dt)}; arrows: direction of -grad h")
    return _write(fig, path)



def fig_displacement_maps(study: Study, path):
    plt = _plt()
    from matplotlib.colors import Normalize
    run = study.baseline()
    geom = study.geometry()
    snaps = _four(run.snapshots(), horizon_time(study))
    data = [run.snapshot(s["name"], "x", "z", "r", "uz") for s in snaps]
    vmax = max(float(np.max(-d["uz"])) if d["uz"].size else 0.0 for d in data)
    norm = Normalize(0.0, vmax if vmax > 0 else 1e-3)
    nr, nc = _grid(len(snaps))
    fig, axes = plt.subplots(nr, nc, figsize=(5 * nc, 2.9 * nr), squeeze=False)
    for ax, s, d in zip(axes.flat, snaps, data):
        coll = disks(ax, d["x"], d["z"], d["r"], -d["uz"], "turbo", norm)
        draw_pipe(ax, geom, run.W_model, openings=run.defects)
        _box_axes(ax, geom)
        ax.set_title(_snap_title(s, run.paper_dt))
    for ax in list(axes.flat)[len(snaps):]:
        ax.axis("off")
    cb = fig.colorbar(coll, ax=axes, shrink=0.8)
    cb.set_label("downward displacement -u_z (m)")
    fig.suptitle(f"{TITLES['fig07_displacement_maps']}, {run.label} ({w_label(run)}, {gwl_label(run)})")
    return _write(fig, path)
