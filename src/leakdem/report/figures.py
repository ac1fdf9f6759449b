"""The paper's figures (4-18, less the experiment's Figure 8) from the artefacts, and
Figures V1-V4 of the scene variations beyond the paper (cases by defect position, layered
ground), drawn whenever a study holds them.

Every figure is a PNG with axes in SI units (stresses in kPa), a legend or colour bar,
and, on time axes, a second axis in the paper's PFC steps (t / paper_dt, the mapping the
case artefacts record). A figure whose inputs are absent is still written, as a panel
that names what is missing, so the workflow's outputs exist and the report says why.

``make_figures(study, out_dir)`` writes them all; each ``fig_*`` function draws one.
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from .study import Missing, Run, Study
from .. import defects
from .. import measure as ms

log = logging.getLogger(__name__)

FIGURES = ("fig04_model", "fig05_shear", "fig06_flow_field", "fig07_displacement_maps",
           "fig09_stress_maps", "fig10_contact_rose", "fig11_force_chains",
           "fig12_peak_displacement_by_W", "fig13_settlement_by_W", "fig14_peak_stress_by_W",
           "fig15_fabric_by_W", "fig16_pits_by_GWL", "fig17_peak_stress_by_GWL",
           "fig18_fabric_by_GWL",
           # Beyond the paper: the scene variations a profile may hold (placeholders otherwise).
           "figV1_settlement_by_defect", "figV2_erosion_by_defect", "figV3_layers_map",
           "figV4_eroded_by_layer")

TITLES = {
    "fig04_model": "Figure 4: the model (bed, pipe and walls)",
    "fig05_shear": "Figure 5: direct-shear stress-displacement curves",
    "fig06_flow_field": "Figure 6: hydraulic head and seepage direction",
    "fig07_displacement_maps": "Figure 7: vertical displacement of the particles",
    "fig09_stress_maps": "Figure 9: vertical stress",
    "fig10_contact_rose": "Figure 10: contact orientations",
    "fig11_force_chains": "Figure 11: force chains before and after leakage",
    "fig12_peak_displacement_by_W": "Figure 12: peak vertical displacement by opening width",
    "fig13_settlement_by_W": "Figure 13: surface settlement at the end, by opening width",
    "fig14_peak_stress_by_W": "Figure 14: peak vertical stress by opening width",
    "fig15_fabric_by_W": "Figure 15: contact retention by opening width",
    "fig16_pits_by_GWL": "Figure 16: pit outlines by groundwater level",
    "fig17_peak_stress_by_GWL": "Figure 17: peak vertical stress by groundwater level",
    "fig18_fabric_by_GWL": "Figure 18: contact retention by groundwater level",
    "figV1_settlement_by_defect": "Figure V1: surface settlement and pit outlines by defect position",
    "figV2_erosion_by_defect": "Figure V2: eroded mass and maximum settlement by defect position",
    "figV3_layers_map": "Figure V3: layered ground, particles by layer and vertical displacement",
    "figV4_eroded_by_layer": "Figure V4: eroded mass by ground layer",
}

DPI = 130


# The figures' style, applied only while one is drawn (``_styled``): matplotlib's global
# settings stay the caller's, so other plots made in the same process (the verification
# gallery's, a user's) keep their own layout.
STYLE = {"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 8, "figure.constrained_layout.use": True}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _styled(draw):
    """``draw`` run inside the figures' style (``STYLE``)."""
    import functools

    @functools.wraps(draw)
    def styled(*args, **kwargs):
        import matplotlib
        with matplotlib.rc_context(STYLE):
            return draw(*args, **kwargs)
    return styled


def _wrap_titles(fig):
    """Wrap long titles to the width they have (about 13 characters per inch at 9 pt)."""
    import textwrap
    w_in = fig.get_figwidth()
    for ax in fig.axes:
        t = ax.get_title()
        if t:
            width = max(20, int(13 * w_in * ax.get_position().width))
            ax.set_title(textwrap.fill(t, width))
    st = getattr(fig, "_suptitle", None)
    if st is not None and st.get_text():
        st.set_text(textwrap.fill(st.get_text(), max(30, int(12 * w_in))))


def _save(fig, path):
    _wrap_titles(fig)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    _plt().close(fig)
    return path


@_styled
def placeholder(path, title, reason):
    """A figure that says why it could not be drawn."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 2.5))
    ax.axis("off")
    ax.set_title(title)
    ax.text(0.5, 0.5, "not available:\n" + reason, ha="center", va="center", wrap=True,
            transform=ax.transAxes)
    return _save(fig, path)


# ---- labels and decorations ---------------------------------------------------------
def w_label(run: Run) -> str:
    s = f"W = {100 * run.W:.0f} cm"
    if math.isfinite(run.W_model) and not math.isclose(run.W_model, run.W, rel_tol=1e-6):
        s += f" (model {100 * run.W_model:.0f} cm)"
    return s


def gwl_label(run: Run) -> str:
    return f"GWL = {run.gwl:g} m" + ("" if run.water else " (no water)")


def paper_step_axis(ax, paper_dt):
    """A top axis in the paper's PFC steps (t / paper_dt)."""
    if not (paper_dt and math.isfinite(paper_dt) and paper_dt > 0):
        return None
    sec = ax.secondary_xaxis("top", functions=(lambda t: t / paper_dt, lambda s: s * paper_dt))
    sec.set_xlabel("paper PFC steps (t / paper dt)")
    return sec


def draw_pipe(ax, geom, opening=None, box=True, openings=None):
    """The pipe, its opening(s) in red (``openings``: ``[(width m, angle deg), ...]``, else
    one ``opening`` wide at the crown) and the box."""
    from matplotlib.patches import Circle, Rectangle
    rp = 0.5 * geom["pipe_diameter"]
    ax.add_patch(Circle((geom["pipe_x"], geom["pipe_z"]), rp, fc="0.85", ec="k", lw=1.0, zorder=3))
    if openings is None and opening and math.isfinite(opening):
        openings = [(opening, 0.0)]
    for k, (w, a) in enumerate(openings or ()):
        # (a width the pipe cannot hold, from a foreign artefact, is drawn as the diameter)
        (xa, za), (xb, zb) = defects.chord_ends(geom["pipe_x"], geom["pipe_z"], rp, min(w, 2.0 * rp), a)
        ax.plot([xa, xb], [za, zb], color="red", lw=2.5, zorder=4,
                label=f"opening {100 * w:.0f} cm" + (f" at {a:g} deg" if a else "") if k == 0 else None)
    if box:
        ax.add_patch(Rectangle((0, 0), geom["width"], geom["height"], fill=False, ec="k", lw=1.5, zorder=3))


def disks(ax, x, z, r, values, cmap, norm=None):
    """Disks of their true size, coloured by ``values``."""
    from matplotlib.collections import EllipseCollection
    coll = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, z]),
                             offset_transform=ax.transData, cmap=cmap, norm=norm, linewidths=0)
    coll.set_array(np.asarray(values, dtype=float))
    ax.add_collection(coll)
    return coll


def _box_axes(ax, geom, pad=0.02):
    ax.set_xlim(-pad * geom["width"], geom["width"] * (1 + pad))
    ax.set_ylim(-pad * geom["height"], geom["height"] * (1 + pad))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")


def _snap_title(s, dt):
    step = s.get("paper_step", s["t"] / dt if dt else math.nan)
    return f"{s.get('label', s['name'])}: t = {s['t']:.3g} s ({float(step):.3g} paper steps)"


def horizon_time(study: Study) -> float:
    """The calibrated evaluation horizon (s) the claims are read at; NaN without one.
    Figures show the state there (the paper's Figures 9 b-d: 1/3, 2/3 and all of it)."""
    if not hasattr(study, "_horizon_t"):
        from .horizon import calibrated_horizon
        try:
            study._horizon_t = calibrated_horizon(study.replicates(study.baseline())).t
        except Missing:
            study._horizon_t = math.nan
    return study._horizon_t


def _four(snaps, t_h=math.nan):
    """Four snapshots: the first (onset) and those nearest 1/3, 2/3 and all of the
    horizon ``t_h``; without a horizon, spread over the run."""
    if math.isfinite(t_h) and len(snaps) > 1:
        ts = np.array([float(s["t"]) for s in snaps])
        idx = [0] + [int(np.argmin(np.abs(ts - f * t_h))) for f in (1 / 3, 2 / 3, 1.0)]
        return [snaps[i] for i in dict.fromkeys(idx)]
    if len(snaps) <= 4:
        return snaps
    idx = np.unique(np.round(np.linspace(0, len(snaps) - 1, 4)).astype(int))
    return [snaps[i] for i in idx]


def _mark_horizon(ax, study, runs):
    t_h = horizon_time(study)
    if math.isfinite(t_h):
        ax.axvline(t_h, color="k", ls="--", lw=0.8, label=f"calibrated horizon {t_h:.3g} s")
    try:
        from .horizon import paper_steps_horizon
        tp = paper_steps_horizon(runs[0]).t
        ax.axvline(tp, color="0.4", ls=":", lw=0.8, label=f"paper's 3e6 steps {tp:.3g} s")
    except Missing:
        pass


def _eval_time(study, run) -> float:
    """The horizon, or the run's end where there is none."""
    t_h = horizon_time(study)
    return t_h if math.isfinite(t_h) else float(run.series("t")[-1])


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
    return _save(fig, path)


# ---- Figure 5: direct shear (drawn by shear_plot) -----------------------------------
def fig_shear(study: Study, path):
    if study.shear is None or not study.shear.exists():
        raise Missing("no shear artefact")
    try:
        from .shear_plot import plot_shear
    except ImportError as exc:
        raise Missing(f"leakdem.report.shear_plot is not available ({exc})") from None
    import matplotlib
    with matplotlib.rc_context({"figure.constrained_layout.use": False}):  # it lays out itself
        plot_shear(study.shear, path)
    return Path(path)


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
    return _save(fig, path)


# ---- Figures 7 and 9: maps at snapshots ---------------------------------------------
def _grid(n):
    return (1, n) if n <= 2 else (2, math.ceil(n / 2))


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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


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
    return _save(fig, path)


# ---- Figures 12-18: comparisons ------------------------------------------------------
def _need(runs, what, n=2):
    if len(runs) < n:
        raise Missing(f"{what} needs at least {n} distinct cases; found {len(runs)}")
    return runs


def _time_series(study, path, runs, series, ylabel, scale, title, label):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for r in runs:
        ax.plot(r.series("t"), r.series(series) * scale, label=f"{r.label}: {label(r)}")
    _mark_horizon(ax, study, runs)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    paper_step_axis(ax, runs[0].paper_dt)
    ax.set_title(title)
    return _save(fig, path)


def fig_peak_displacement_by_W(study, path):
    runs = _need(study.w_series(), "Figure 12")
    return _time_series(study, path, runs, "peak_disp", "peak downward particle displacement (m)", 1.0,
                        f"{TITLES['fig12_peak_displacement_by_W']} ({gwl_label(runs[0])})", w_label)


def fig_peak_stress_by_W(study, path):
    runs = _need(study.w_series(), "Figure 14")
    return _time_series(study, path, runs, "peak_szz", "domain peak vertical stress (kPa)", 1e-3,
                        f"{TITLES['fig14_peak_stress_by_W']} ({gwl_label(runs[0])})", w_label)


def fig_peak_stress_by_GWL(study, path):
    runs = _need(study.gwl_series(), "Figure 17")
    return _time_series(study, path, runs, "peak_szz", "domain peak vertical stress (kPa)", 1e-3,
                        f"{TITLES['fig17_peak_stress_by_GWL']} ({w_label(runs[0])})", gwl_label)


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
    return _save(fig, path)


def _fabric_bars(study, path, runs, xlabel, xvals, labels, title):
    plt = _plt()
    t = _eval_time(study, runs[0])
    if all(r.has("fabric/counts_domain") for r in runs):
        from .claims import retention
        fab = [retention(r, t) for r in runs]
        RH, RV, D = [f[1] for f in fab], [f[2] for f in fab], [f[3] for f in fab]
        where = f"whole domain at t = {t:.3g} s"
    else:
        RH = [r.final("R_H") for r in runs]
        RV = [r.final("R_V") for r in runs]
        D = [r.final("delta_HV") for r in runs]
        where = "fabric region at the end"
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8))
    k = np.arange(len(runs))
    a.bar(k - 0.18, RH, 0.36, label="R_H (0 +- 15, 180 +- 15 deg)")
    a.bar(k + 0.18, RV, 0.36, label="R_V (90 +- 15, 270 +- 15 deg)")
    a.set_xticks(k, labels)
    a.set_xlabel(xlabel)
    a.set_ylabel("sector-mean contact retention R = N / N0 (-)")
    lo = min(min(RH), min(RV))
    a.set_ylim(max(0.0, lo - 0.1), 1.02)
    a.legend(loc="lower left")
    a.set_title(f"(a) sector-mean retention, {where}", fontsize=9)
    b.plot(xvals, D, "o-", color="tab:red", label="Delta_HV = R_V - R_H")
    b.set_xlabel(xlabel)
    b.set_ylabel("Delta_HV (-)")
    b.grid(alpha=0.3)
    b.legend()
    b.set_title("(b) horizontal-vertical difference")
    fig.suptitle(title)
    return _save(fig, path)


def fig_fabric_by_W(study, path):
    runs = _need(study.w_series(), "Figure 15")
    return _fabric_bars(study, path, runs, "opening width W at the paper's scale (cm)",
                        [100 * r.W for r in runs], [f"{100 * r.W:.0f}" for r in runs],
                        f"{TITLES['fig15_fabric_by_W']} ({gwl_label(runs[0])})")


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
    return _save(fig, path)


# ---- Figures V1-V4: the scene variations beyond the paper ----------------------------
def defect_label(run: Run, gwl: bool = False) -> str:
    """The case and its openings: the main one at the paper's scale, the others as the
    model has them (``defects_json`` records model widths); ``gwl``: its water level too."""
    (_, a0), extra = run.defects[0], run.defects[1:]
    s = f"{run.label}: {w_label(run)} at {a0:g} deg" + (" (crown)" if a0 == 0 else "")
    for w, a in extra:
        s += f" + {100 * w:.0f} cm (model) at {a:g} deg"
    return s + (f", {gwl_label(run)}" if gwl else "")


def _water_title(runs) -> tuple[str, bool]:
    """``(title part, whether each label must name its water level)``."""
    if len({round(r.gwl, 9) for r in runs}) == 1:
        return f" ({gwl_label(runs[0])})", False
    return "", True


def _common_time(study, runs) -> tuple[float, str]:
    """The evaluation time every run reaches and how to say it: the horizon, or the end
    of the shortest run where that comes first (or there is no horizon)."""
    t_h = horizon_time(study)
    t_end = min(float(r.series("t")[-1]) for r in runs)
    if math.isfinite(t_h) and t_h <= t_end:
        return t_h, f"at the calibrated horizon t = {t_h:.3g} s"
    return t_end, f"at the end{' of the shortest case' if len(runs) > 1 else ''}, t = {t_end:.3g} s"


def _openings_short(run: Run) -> str:
    """'17 cm at 45 deg' (the main opening at the paper's scale) '+ 13 cm (model) at 180 deg'."""
    (_, a0), extra = run.defects[0], run.defects[1:]
    return f"{100 * run.W:.0f} cm at {a0:g} deg" + "".join(f" + {100 * w:.0f} cm (model) at {a:g} deg"
                                                            for w, a in extra)


def _mouths(run: Run, geom) -> list:
    """``(x, z)`` of each opening's centre on the pipe (m), from ``leakdem.defects``."""
    rp = 0.5 * geom["pipe_diameter"]
    return [defects.mouth(geom["pipe_x"], geom["pipe_z"], rp, a) for _, a in run.defects]


def fig_settlement_by_defect(study: Study, path):
    plt = _plt()
    runs = study.defect_comparison()
    geom = study.geometry()
    t_ev, when = _common_time(study, runs)
    wt, each_gwl = _water_title(runs)
    H, L = geom["height"], geom["width"]
    rp = 0.5 * geom["pipe_diameter"]
    z_lo = max(0.0, geom["pipe_z"] - 1.5 * rp)
    hb = 7.5 * (H - z_lo) / L  # the section drawn to scale, about 7.5 in wide
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 3.0 + hb + 0.9), gridspec_kw={"height_ratios": [3.0, hb]})
    x0h0 = None
    for k, r in enumerate(runs):
        c = f"C{k}"
        x, h, h0 = r.surface_at(t_ev)
        s = h0 - h
        i = int(np.nanargmax(s))
        a.plot(x, s, color=c, label=f"{defect_label(r, each_gwl)}; max {s[i]:.3g} m at x = {x[i]:.2f} m")
        for j, (xm, _) in enumerate(_mouths(r, geom)):
            a.axvline(xm, color=c, ls=":", lw=1.0)
            a.plot([xm], [0.0], marker="v", color=c, ms=7, clip_on=False, zorder=5,
                   label="opening centre (on the pipe)" if k == 0 and j == 0 else None)
        b.plot(x, h, color=c, lw=1.3, label=f"{r.label}, surface")
        b.fill_between(x, h, h0, where=h < h0, color=c, alpha=0.25, lw=0)
        if x0h0 is None:
            x0h0 = (x, h0)
    a.invert_yaxis()
    a.set_xlim(0, L)
    a.set_xlabel("x (m)")
    a.set_ylabel("surface settlement s (m, downward +)")
    a.grid(alpha=0.3)
    a.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    t_s = float(runs[0].series("t")[runs[0].sample_index(t_ev)])
    a.set_title(f"(a) settlement troughs {when} (the sample at {t_s:.3g} s); dotted: the "
                "vertical through each opening's centre")
    b.plot(*x0h0, color="0.4", ls="--", lw=1, label="initial surface")
    draw_pipe(b, geom, openings=[], box=False)
    b.plot([0, 0, L, L], [H, 0, 0, H], color="k", lw=1.5)  # the walls (no lid: the surface is free)
    for k, r in enumerate(runs):
        for j, (w, ang) in enumerate(r.defects):
            # (a width the pipe cannot hold, from a foreign artefact, is drawn as the diameter)
            (xa, za), (xb, zb) = defects.chord_ends(geom["pipe_x"], geom["pipe_z"], rp, min(w, 2.0 * rp), ang)
            b.plot([xa, xb], [za, zb], color=f"C{k}", lw=5.0 - 1.5 * min(k, 2), solid_capstyle="butt", zorder=4 + k,
                   label=f"{r.label}, opening {100 * w:.0f} cm (model) at {ang:g} deg")
    b.set_xlim(-0.02 * L, 1.02 * L)
    b.set_ylim(z_lo, 1.03 * H)
    b.set_aspect("equal")
    b.set_xlabel("x (m)")
    b.set_ylabel("z (m)")
    b.legend(fontsize=7, loc="center", bbox_to_anchor=(0.5, 0.55), ncols=2)
    b.set_title(f"(b) pit outlines (shaded: the pit) {when}, to scale, the pipe and each "
                "case's openings")
    dt = runs[0].paper_dt
    fig.suptitle(f"{TITLES['figV1_settlement_by_defect']}{wt}"
                 + (f"; t = {t_ev / dt:.3g} paper steps" if dt and math.isfinite(dt) else ""))
    return _save(fig, path)


def fig_erosion_by_defect(study: Study, path):
    plt = _plt()
    runs = study.defect_comparison()
    t_h = horizon_time(study)
    wt, each_gwl = _water_title(runs)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4))
    for ax, (series, unit, ylabel, tag) in zip(axes, (
            ("removed_mass", "kg/m", "eroded mass (kg per m run)", "(a) eroded mass"),
            ("max_settlement", "m", "maximum surface settlement (m)", "(b) maximum surface settlement"))):
        for k, r in enumerate(runs):
            y = r.series(series)
            at = f"{r.at(series, t_h):.4g} at {t_h:.3g} s, " if math.isfinite(t_h) else ""
            ax.plot(r.series("t"), y, color=f"C{k}",
                    label=f"{r.label} ({_openings_short(r)}{', ' + gwl_label(r) if each_gwl else ''}): "
                          f"{at}{y[-1]:.4g} {unit} at the end")
        _mark_horizon(ax, study, runs)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        paper_step_axis(ax, runs[0].paper_dt)
        ax.set_title(tag)
    fig.suptitle(f"{TITLES['figV2_erosion_by_defect']}{wt}; openings at the paper's scale, angle from the "
                 f"crown, + towards +x")
    return _save(fig, path)


LAYER_COLOURS = ("#d8b365", "#5ab4ac", "#8c510a", "#01665e", "#f6e8c3", "#c7eae5")


def _layer_legend(layers):
    from matplotlib.patches import Patch
    return [Patch(color=LAYER_COLOURS[k % len(LAYER_COLOURS)],
                  label=f"{L.get('name', f'layer{k}')}: r {1e3 * L['r_min']:.0f}-{1e3 * L['r_max']:.0f} mm, "
                        f"{L['density']:g} kg/m3") for k, L in enumerate(layers)]


def _interfaces(ax, conf, meas, label=True):
    from matplotlib import patheffects
    halo = [patheffects.withStroke(linewidth=3, foreground="w")]  # visible on grains and on dark maps
    for zc, zm in zip(conf, meas):
        ax.axhline(zc, color="k", ls="--", lw=1.1, path_effects=halo, zorder=5,
                   label=f"configured interface {zc:.3f} m" if label else None)
        if math.isfinite(zm):
            ax.axhline(zm, color="m", ls=":", lw=1.4, path_effects=halo, zorder=5,
                       label=f"interface measured in the bed (t = 0) {zm:.3f} m" if label else None)


def fig_layers_map(study: Study, path):
    plt = _plt()
    from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
    layers = study.ground_layers()
    conf, meas = study.layer_interfaces()
    if not study.runs:
        raise Missing("no case artefacts")
    runs = study.runs[:4]
    geom = study.geometry()
    t_h = horizon_time(study)
    picks = [(r, _four(r.snapshots(), t_h)[-1]) for r in runs]
    data = [r.snapshot(s["name"], "x", "z", "r", "uz", "layer") for r, s in picks]
    n = len(layers)
    cmap = ListedColormap([LAYER_COLOURS[k % len(LAYER_COLOURS)] for k in range(n)])
    lnorm = BoundaryNorm(np.arange(-0.5, n), n)
    vmax = max(float(np.max(-d["uz"])) if d["uz"].size else 0.0 for d in data)
    unorm = Normalize(0.0, vmax if vmax > 0 else 1e-3)
    fig, axes = plt.subplots(len(runs), 2, figsize=(11, 3.3 * len(runs) + 0.8), squeeze=False)
    for row, ((r, s), d) in enumerate(zip(picks, data)):
        a, b = axes[row]
        disks(a, d["x"], d["z"], d["r"], d["layer"], cmap, lnorm)
        coll = disks(b, d["x"], d["z"], d["r"], -d["uz"], "turbo", unorm)
        for ax in (a, b):
            _interfaces(ax, conf, meas, label=ax is a and row == 0)
            draw_pipe(ax, geom, r.W_model, openings=r.defects)
            _box_axes(ax, geom)
        a.set_title(f"{r.label} ({w_label(r)}, {gwl_label(r)}), by layer; {_snap_title(s, r.paper_dt)}")
        b.set_title(f"{r.label}, downward displacement; {_snap_title(s, r.paper_dt)}")
    cb = fig.colorbar(coll, ax=axes[:, 1].tolist(), shrink=0.8)
    cb.set_label("downward displacement -u_z (m)")
    h, lab = axes[0, 0].get_legend_handles_labels()
    fig.legend(_layer_legend(layers) + h, [p.get_label() for p in _layer_legend(layers)] + lab,
               loc="outside lower center", ncols=2, fontsize=7)
    more = f"; the first {len(runs)} of {len(study.runs)} cases" if len(study.runs) > len(runs) else ""
    fig.suptitle(f"{TITLES['figV3_layers_map']}: the snapshot nearest the "
                 f"{'calibrated horizon' if math.isfinite(t_h) else 'end'}{more}")
    return _save(fig, path)


def fig_eroded_by_layer(study: Study, path):
    plt = _plt()
    layers = study.ground_layers()
    if not study.runs:
        raise Missing("no case artefacts")
    runs = study.runs
    split = [study.eroded_by_layer(r) for r in runs]
    names = [L.get("name", f"layer{k}") for k, L in enumerate(layers)]
    t_ev, when = _common_time(study, runs)
    styles = ("-", "--", "-.", ":")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw={"width_ratios": [1.4, 1.0]})
    for i, (r, (t, m)) in enumerate(zip(runs, split)):
        ls = styles[i % len(styles)]
        a.plot(t, m.sum(axis=0), color="k", ls=ls, lw=1.0, label=f"{r.label} ({gwl_label(r)}): all layers")
        for k in range(len(layers)):
            a.plot(t, m[k], color=LAYER_COLOURS[k % len(LAYER_COLOURS)], ls=ls, lw=1.8,
                   label=f"{r.label}: {names[k]}")
    _mark_horizon(a, study, runs)
    a.set_xlabel("time t (s)")
    a.set_ylabel("eroded mass so far (kg per m run)")
    a.grid(alpha=0.3)
    a.legend(fontsize=7, loc="upper left")
    paper_step_axis(a, runs[0].paper_dt)
    a.set_title("(a) eroded mass by the removed grains' layer (bed layer of each removed id)")
    # (b) each case's mass by layer at the evaluation time and at the end, stacked.
    ticks, tick_lab = [], []
    for i, (r, (t, m)) in enumerate(zip(runs, split)):
        for j, (tt, tag) in enumerate(((t_ev, f"t = {t_ev:.3g} s"), (float(t[-1]), f"end {t[-1]:.3g} s"))):
            x = 2.6 * i + j
            col = np.array([np.interp(tt, t, mk) for mk in m])  # as Run.at reads a series
            tot = float(col.sum())
            bottom = 0.0
            for k in range(len(layers)):
                b.bar(x, col[k], 0.8, bottom=bottom, color=LAYER_COLOURS[k % len(LAYER_COLOURS)],
                      label=names[k] if i == 0 and j == 0 else None)
                if tot > 0 and col[k] > 0.06 * tot:
                    b.text(x, bottom + 0.5 * col[k], f"{col[k]:,.0f}\n({100 * col[k] / tot:.0f} %)",
                           ha="center", va="center", fontsize=6.5)
                bottom += col[k]
            ticks.append(x)
            tick_lab.append(f"{r.label}\n{tag}")
    b.set_xticks(ticks, tick_lab, fontsize=7)
    b.set_ylabel("eroded mass (kg per m run)")
    b.legend(fontsize=7, loc="upper left")
    b.grid(alpha=0.3, axis="y")
    b.set_title(f"(b) by layer {when} and at the end (kg/m, share of the case's total)")
    fig.suptitle(TITLES["figV4_eroded_by_layer"])
    return _save(fig, path)


DRAW = {
    "fig04_model": fig_model,
    "fig05_shear": fig_shear,
    "fig06_flow_field": fig_flow_field,
    "fig07_displacement_maps": fig_displacement_maps,
    "fig09_stress_maps": fig_stress_maps,
    "fig10_contact_rose": fig_contact_rose,
    "fig11_force_chains": fig_force_chains,
    "fig12_peak_displacement_by_W": fig_peak_displacement_by_W,
    "fig13_settlement_by_W": fig_settlement_by_W,
    "fig14_peak_stress_by_W": fig_peak_stress_by_W,
    "fig15_fabric_by_W": fig_fabric_by_W,
    "fig16_pits_by_GWL": fig_pits_by_GWL,
    "fig17_peak_stress_by_GWL": fig_peak_stress_by_GWL,
    "fig18_fabric_by_GWL": fig_fabric_by_GWL,
    "figV1_settlement_by_defect": fig_settlement_by_defect,
    "figV2_erosion_by_defect": fig_erosion_by_defect,
    "figV3_layers_map": fig_layers_map,
    "figV4_eroded_by_layer": fig_eroded_by_layer,
}
assert tuple(DRAW) == FIGURES
DRAW = {name: _styled(draw) for name, draw in DRAW.items()}


def make_figures(study: Study, out_dir, only=None) -> dict:
    """Write every figure to ``out_dir/<name>.png``; ``{name: None or why it is a placeholder}``
    (also written to ``out_dir/status.json`` when all are drawn, for the report)."""
    out_dir = Path(out_dir)
    status = {}
    for name in FIGURES:
        if only and name not in only:
            continue
        path = out_dir / f"{name}.png"
        try:
            DRAW[name](study, path)
            status[name] = None
        except Missing as exc:
            log.warning("%s: drawn as a placeholder: %s", name, exc)
            placeholder(path, TITLES[name], str(exc))
            status[name] = str(exc)
    if not only:
        import json
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "status.json").write_text(json.dumps(status, indent=1))
    return status
