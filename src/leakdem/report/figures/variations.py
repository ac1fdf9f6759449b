"""Figures V1-V4: the scene variations beyond the paper, drawn whenever a study holds them:
settlement troughs and pit outlines by defect position with each case's openings to
scale (V1), eroded mass and maximum settlement by defect position (V2), a layered ground's
particles by layer beside their vertical displacement (V3), and the eroded mass split by
the removed grains' layer (V4).
"""
from __future__ import annotations

import math

import numpy as np

from ..study import Missing, Run, Study
from ... import defects
from .common import (TITLES, _box_axes, _four, _mark_horizon, _plt, _snap_title, _write, disks, draw_pipe,
                     gwl_label, horizon_time, paper_step_axis, w_label)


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
    return _write(fig, path)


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
    return _write(fig, path)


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
    return _write(fig, path)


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
    return _write(fig, path)
