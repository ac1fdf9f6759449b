"""What every figure shares: the names and titles (``FIGURES``, ``TITLES``), the style and
the writer, the placeholder, the labels and decorations (the pipe and its openings, disks
of their true size, the paper's PFC steps on a second axis), the calibrated horizon and
the snapshots nearest it, and the comparison helpers of Figures 12-18 (a time series per
case, the contact-retention bars). It draws no figure of its own but the placeholder.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from ... import defects
from ...io import save_figure
from ..study import Missing, Run, Study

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
    save_figure(fig, path, DPI)
    _plt().close(fig)
    return path


def _write(fig, path):
    """``_save`` as the package ``leakdem.report.figures`` holds it now: every section
    writes through that one name, so replacing it there (to read every text a figure
    shows) reaches the figures of all sections."""
    return sys.modules[__package__]._save(fig, path)


@_styled
def placeholder(path, title, reason):
    """A figure that says why it could not be drawn."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 2.5))
    ax.axis("off")
    ax.set_title(title)
    ax.text(0.5, 0.5, "not available:\n" + reason, ha="center", va="center", wrap=True,
            transform=ax.transAxes)
    return _write(fig, path)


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
        from ..horizon import calibrated_horizon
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
        from ..horizon import paper_steps_horizon
        tp = paper_steps_horizon(runs[0]).t
        ax.axvline(tp, color="0.4", ls=":", lw=0.8, label=f"paper's 3e6 steps {tp:.3g} s")
    except Missing:
        pass


def _eval_time(study, run) -> float:
    """The horizon, or the run's end where there is none."""
    t_h = horizon_time(study)
    return t_h if math.isfinite(t_h) else float(run.series("t")[-1])


# ---- Figures 7 and 9: maps at snapshots ---------------------------------------------
def _grid(n):
    return (1, n) if n <= 2 else (2, math.ceil(n / 2))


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


def _fabric_bars(study, path, runs, xlabel, xvals, labels, title):
    plt = _plt()
    t = _eval_time(study, runs[0])
    if all(r.has("fabric/counts_domain") for r in runs):
        from ..claims import retention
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
    return _write(fig, path)
