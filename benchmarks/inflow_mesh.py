"""The fluid mesh's own error in the inflow, on frozen packings.

The default run's mesh spread (docs/runs/default_run.md) compares whole coupled runs: a
finer mesh also moves every grain, so the inflow it reports mixes the mesh's error with
the trajectory's. This study takes the packings a case artefact saved (its snapshots),
holds them still and solves the seepage alone on meshes x1 (the profile's cell sizes),
x0.5, x0.25 and x0.125 of them, as the convergence study scales them
(`seepage.cell_far_diameters`, `cell_defect_diameters`). The artefact may be a mesh variant
of the profile's case (the convergence study's runs at other cell sizes): its packings,
solved on the same meshes, then tell the trajectory's part from the mesh's. Each row gives the inflow through
the top, the outflow through the opening, the solve's mass imbalance and the deviation
from the finest mesh, and the spread of all meshes; the observed order p and a Richardson
estimate of the mesh-converged inflow come from the three finest meshes where their
differences shrink monotonically at an order between 0.5 and 4.

    python benchmarks/inflow_mesh.py [--config results/default/config.yaml]
        [--case results/default/cases/W0.15_gwl4_r0.h5]
        [--factors 1 0.5 0.25 0.125] [--snapshots 0 4 12] [--out results/default/inflow_mesh.md]

Costs seconds per solve (the finest mesh, ~10^5 cells, a few seconds) on one core.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def coupling_for(rc, case_name, width, factor, cache):
    from leakdem.config import seepage_params
    from leakdem.seepage import SeepageCoupling
    sp = rc.seepage
    scaled = dataclasses.replace(rc, seepage=dataclasses.replace(
        sp, cell_far_diameters=sp.cell_far_diameters * factor,
        cell_defect_diameters=sp.cell_defect_diameters * factor))
    return SeepageCoupling(seepage_params(scaled, scaled.cases[case_name], width), cache)


# Orders a cell-centred finite-volume solve can show; outside them the differences are
# not in the asymptotic range (or are the packing's round-off) and extrapolation is refused.
ORDER_RANGE = (0.5, 4.0)
MESH_KEYS = ("cell_far_diameters", "cell_defect_diameters")


def richardson(f, q, orders=ORDER_RANGE):
    """Observed order and extrapolated value from three meshes refined by a constant ratio
    (``f`` coarse to fine), or nans where the differences do not shrink monotonically at an
    order within ``orders``."""
    (h1, h2, h3), (q1, q2, q3) = f, q
    r = h1 / h2
    if not math.isclose(r, h2 / h3, rel_tol=1e-9) or (q1 - q2) * (q2 - q3) <= 0 or abs(q2 - q3) >= abs(q1 - q2):
        return math.nan, math.nan
    p = math.log(abs(q1 - q2) / abs(q2 - q3)) / math.log(r)
    if not orders[0] <= p <= orders[1]:
        return math.nan, math.nan
    return p, q3 + (q3 - q2) / (r ** p - 1.0)


def main(argv=None):
    from leakdem.config import load_profile
    from leakdem.report.study import Run
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=REPO / "results/default/config.yaml",
                    help="the profile the artefact ran (the workflow writes it to results/<profile>/config.yaml)")
    ap.add_argument("--case", type=Path, default=REPO / "results/default/cases/W0.15_gwl4_r0.h5")
    ap.add_argument("--case-name", default="2", help="the profile's case the artefact ran (default: 2)")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5, 0.25, 0.125])
    ap.add_argument("--snapshots", type=int, nargs="+", default=[0, 4, 12],
                    help="snapshot indices (0: the onset; the default run saves 13)")
    ap.add_argument("--out", type=Path, default=REPO / "results/default/inflow_mesh.md")
    a = ap.parse_args(argv)
    factors = sorted(a.factors, reverse=True)
    run = Run(a.case)
    _, rc = load_profile(a.config)
    recorded = run.config().get("seepage", {})
    # The seepage model is the profile's, so the profile must be the one the artefact ran;
    # only the cell sizes may differ (a mesh variant's packing), the factors being the
    # profile's cell sizes' multiples.
    differ = {k: (v, getattr(rc.seepage, k)) for k, v in recorded.items()
              if hasattr(rc.seepage, k) and not isinstance(v, (dict, list)) and v != getattr(rc.seepage, k)
              and k not in MESH_KEYS}
    if differ or run.W_model != rc.opening_width(rc.cases[a.case_name]):
        raise SystemExit(f"{a.case} did not run case {a.case_name} of {a.config} (seepage differs: {differ}; "
                         f"opening {run.W_model} m)")
    snaps = run.snapshots()
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        cps = {}
        for f in factors:
            t0 = time.perf_counter()
            cps[f] = coupling_for(rc, a.case_name, run.W_model, f, cache)
            print(f"mesh x{f:g}: {cps[f].n_cells} cells ({time.perf_counter() - t0:.1f} s to mesh)", flush=True)
        for k in a.snapshots:
            s = snaps[k]
            xyz = run.snapshot(s["name"], "x", "z", "r")
            for f in factors:
                t0 = time.perf_counter()
                cps[f].update(xyz["x"], xyz["z"], xyz["r"])
                b = cps[f].boundary_fluxes()
                rows.append({"snapshot": k, "t": float(s["t"]), "label": s.get("label", ""), "factor": f,
                             "cells": cps[f].n_cells, "inflow": b["inflow_top"], "outflow": b["outflow_defect"],
                             "imbalance": b["imbalance"], "seconds": time.perf_counter() - t0})
                print(f"  t = {float(s['t']):.2f} s, x{f:g}: inflow {b['inflow_top']:.4f} m^2/s, "
                      f"imbalance {b['imbalance']:.1e}", flush=True)
    lines = ["# The fluid mesh's own error in the inflow (frozen packings)", "",
             f"Case artefact `{a.case.name}` (case {a.case_name}, particle_scale "
             f"{rc.scene.particles.particle_scale:g}); each snapshot's packing held still and the seepage "
             "solved alone on every mesh (`python benchmarks/inflow_mesh.py`). Deviation from the finest mesh; "
             "p and the converged inflow by Richardson extrapolation over the three finest meshes, where they "
             f"converge at an order in {ORDER_RANGE[0]:g}-{ORDER_RANGE[1]:g}.", "",
             "| snapshot | t | mesh factor | fluid cells | inflow | outflow | imbalance | vs finest | solve |",
             "|---|---|---|---|---|---|---|---|---|"]
    for k in a.snapshots:
        mine = [r for r in rows if r["snapshot"] == k]
        ref = mine[-1]["inflow"]
        for r in mine:
            dev = "ref" if r is mine[-1] else f"{100 * (r['inflow'] / ref - 1):+.2f} %"
            lines.append(f"| {r['label']} | {r['t']:.2f} s | {r['factor']:g} | {r['cells']:,} | {r['inflow']:.4f} m^2/s | "
                         f"{r['outflow']:.4f} m^2/s | {r['imbalance']:.1e} | {dev} | {r['seconds']:.1f} s |")
        if len(mine) >= 3:
            p, q_inf = richardson([r["factor"] for r in mine[-3:]], [r["inflow"] for r in mine[-3:]])
            q = [r["inflow"] for r in mine]
            spread = f"spread {100 * (max(q) - min(q)) / abs(ref):.2f} % of the finest"
            if math.isfinite(q_inf):
                lines.append(f"| {mine[0]['label']}: extrapolated | | 0 | | {q_inf:.4f} m^2/s | | | default mesh "
                             f"{100 * (mine[0]['inflow'] / q_inf - 1):+.2f} % (p = {p:.2f}); {spread} | |")
            else:
                lines.append(f"| {mine[0]['label']}: all meshes | | | | | | | {spread} (no order in "
                             f"{ORDER_RANGE[0]:g}-{ORDER_RANGE[1]:g}: not extrapolated) | |")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
