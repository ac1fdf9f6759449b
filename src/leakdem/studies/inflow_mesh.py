"""The fluid mesh's own error in the inflow, on frozen packings.

The default run's mesh spread (docs/runs/default_run.md) compares whole coupled runs: a
finer mesh also moves every grain, so the inflow it reports mixes the mesh's error with
the trajectory's. This study takes the packings a case artefact saved (its snapshots, picked by time),
holds them still and solves the seepage alone on meshes x1 (the profile's cell sizes),
x0.5, x0.25 and x0.125 of them, as the convergence study scales them
(`seepage.cell_far_diameters`, `cell_defect_diameters`). Each row gives the inflow through
the top, the outflow through the opening, the solve's mass imbalance and the deviation
from the finest mesh, and the spread of all meshes; the observed order p and a Richardson
estimate of the mesh-converged inflow come from the three finest meshes where their
differences shrink monotonically at an order between 0.5 and 4. Beside them, the coupled
run's own record at the snapshot's time and that record's jitter: the relative standard
deviation of its inflow series about a quadratic trend within +-1 s, the part of a
one-instant reading that neither mesh nor packing explains.

Several artefacts may be given: mesh variants of the profile's case (the convergence
study's runs at other cell sizes, `results/<profile>/convergence/cases/mesh_factor-*.h5`)
beside the profile's own run. Solved on the same meshes, their packings then tell the
trajectory's part (the packings' spread on the finest mesh) from the mesh's (the meshes'
spread on one packing).

    python -m leakdem.studies.inflow_mesh [--config results/default/config.yaml]
        [--case results/default/cases/W0.15_gwl4_r0.h5 [more artefacts]]
        [--factors 1 0.5 0.25 0.125] [--times 0 3 end] [--out results/default/inflow_mesh.md]

Costs seconds per solve (the finest mesh, ~10^5 cells, a few seconds) on one core.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def coupling_for(rc, case_name, width, factor, cache):
    from ..config import seepage_params
    from ..seepage import SeepageCoupling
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


# Half-width of the window (s) over which the coupled record's jitter is measured: about
# ten samples either side at the profile's 0.1 s output interval.
JITTER_HALF_WINDOW = 1.0


def jitter(t, q, t0, half_window=JITTER_HALF_WINDOW):
    """Relative standard deviation of ``q(t)`` about a quadratic trend fitted within
    ``half_window`` of ``t0``; nan where the window holds fewer than 7 samples."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    m = np.abs(t - t0) <= half_window
    if m.sum() < 7:
        return math.nan
    trend = np.polyval(np.polyfit(t[m] - t0, q[m], 2), t[m] - t0)
    return float(np.std(q[m] / trend - 1.0))


def check_artefact(run, rc, path, case_name):
    """The seepage model is the profile's, so the profile must be the one the artefact ran;
    only the cell sizes may differ (a mesh variant's packing), the study's factors being
    multiples of the profile's cell sizes."""
    recorded = run.config().get("seepage", {})
    differ = {k: (v, getattr(rc.seepage, k)) for k, v in recorded.items()
              if hasattr(rc.seepage, k) and not isinstance(v, (dict, list)) and v != getattr(rc.seepage, k)
              and k not in MESH_KEYS}
    if differ or run.W_model != rc.opening_width(rc.cases[case_name]):
        raise SystemExit(f"{path} did not run case {case_name} of the profile (seepage differs: {differ}; "
                         f"opening {run.W_model} m)")


# How far (s) a saved snapshot may lie from a requested time (snapshots are saved at
# round times, with the run's step-size rounding).
SNAPSHOT_TOLERANCE = 0.05


def pick_snapshots(snaps, requests):
    """The saved snapshot for each requested time ('end': the last one), or None where the
    artefact saved none within SNAPSHOT_TOLERANCE."""
    times = np.array([float(s["t"]) for s in snaps])
    out = {}
    for req in requests:
        if req == "end":
            out[req] = snaps[-1]
            continue
        k = int(np.argmin(np.abs(times - float(req))))
        out[req] = snaps[k] if abs(times[k] - float(req)) <= SNAPSHOT_TOLERANCE else None
    return out


def solve_artefact(run, cps, factors, requests, fresh=None):
    """Solve each requested snapshot's packing on every mesh. ``fresh(f)``, where given, makes
    a new coupling for each solve: under the onset-flux inlet a coupling holds the flux of
    its first solve, so each packing gets its own onset solve (the head at the water table)."""
    picked = pick_snapshots(run.snapshots(), requests)
    ts, qs = run.series("t"), run.series("inflow")
    rows = []
    for req, s in picked.items():
        if s is None:
            print(f"  {run.path.name}: no snapshot at {req} s", flush=True)
            continue
        t = float(s["t"])
        xyz = run.snapshot(s["name"], "x", "z", "r")
        record, record_jitter = float(np.interp(t, ts, qs)), jitter(ts, qs, t)
        for f in factors:
            cp = fresh(f) if fresh is not None else cps[f]
            t0 = time.perf_counter()
            cp.update(xyz["x"], xyz["z"], xyz["r"])
            b = cp.boundary_fluxes()
            rows.append({"request": req, "t": t, "label": s.get("label", ""), "factor": f,
                         "cells": cp.n_cells, "inflow": b["inflow_top"], "outflow": b["outflow_defect"],
                         "imbalance": b["imbalance"], "seconds": time.perf_counter() - t0,
                         "record": record, "jitter": record_jitter})
            print(f"  {run.path.name}, t = {t:.2f} s, x{f:g}: inflow {b['inflow_top']:.4f} m^2/s, "
                  f"imbalance {b['imbalance']:.1e}", flush=True)
    return rows


def artefact_table(rows, requests):
    lines = ["| snapshot | t | mesh factor | fluid cells | inflow | outflow | imbalance | vs finest | solve |",
             "|---|---|---|---|---|---|---|---|---|"]
    for req in requests:
        mine = [r for r in rows if r["request"] == req]
        if not mine:
            lines.append(f"| no snapshot at {req} s | | | | | | | | |")
            continue
        ref = mine[-1]["inflow"]
        for r in mine:
            dev = "ref" if r is mine[-1] else f"{100 * (r['inflow'] / ref - 1):+.2f} %"
            lines.append(f"| {r['label']} | {r['t']:.2f} s | {r['factor']:g} | {r['cells']:,} | {r['inflow']:.4f} m^2/s | "
                         f"{r['outflow']:.4f} m^2/s | {r['imbalance']:.1e} | {dev} | {r['seconds']:.1f} s |")
        q = [r["inflow"] for r in mine]
        spread = f"spread {100 * (max(q) - min(q)) / abs(ref):.2f} % of the finest"
        if len(mine) >= 3:
            p, q_inf = richardson([r["factor"] for r in mine[-3:]], [r["inflow"] for r in mine[-3:]])
            if math.isfinite(q_inf):
                lines.append(f"| {mine[0]['label']}: extrapolated | | 0 | | {q_inf:.4f} m^2/s | | | default mesh "
                             f"{100 * (mine[0]['inflow'] / q_inf - 1):+.2f} % (p = {p:.2f}); {spread} | |")
            else:
                lines.append(f"| {mine[0]['label']}: all meshes | | | | | | | {spread} (no order in "
                             f"{ORDER_RANGE[0]:g}-{ORDER_RANGE[1]:g}: not extrapolated) | |")
        jit = mine[0]["jitter"]
        jit_text = f"jitter {100 * jit:.1f} % within +-{JITTER_HALF_WINDOW:g} s" if math.isfinite(jit) else "jitter -"
        lines.append(f"| {mine[0]['label']}: the coupled run's record | | | | {mine[0]['record']:.4f} m^2/s | | | "
                     f"{100 * (mine[0]['record'] / ref - 1):+.2f} %; {jit_text} | |")
    return lines


def parts_table(by_artefact, requests):
    """Per snapshot time: the packings' spread on the finest mesh (the trajectory's part),
    the largest meshes' spread on one packing (the mesh's part), the coupled records'
    spread (what comparing the runs sees) and the largest jitter."""
    names = list(by_artefact)
    lines = ["| snapshot | t | packings: spread on the finest mesh | meshes: largest spread on one packing "
             "| coupled records: spread | largest jitter of a record |", "|---|---|---|---|---|---|"]
    for req in requests:
        per = {n: [r for r in by_artefact[n] if r["request"] == req] for n in names}
        if not all(per.values()):
            lines.append(f"| {req} s | - | not saved by every artefact: not compared | | | |")
            continue
        times = [rs[0]["t"] for rs in per.values()]
        if max(times) - min(times) > SNAPSHOT_TOLERANCE:
            lines.append(f"| {req} | - | saved at different times ({min(times):.2f}-{max(times):.2f} s): "
                         "not compared | | | |")
            continue
        finest = [rs[-1]["inflow"] for rs in per.values()]
        ref = float(np.mean(finest))
        mesh = max((max(r["inflow"] for r in rs) - min(r["inflow"] for r in rs)) / rs[-1]["inflow"] for rs in per.values())
        records = [rs[0]["record"] for rs in per.values()]
        jits = [rs[0]["jitter"] for rs in per.values() if math.isfinite(rs[0]["jitter"])]
        rs0 = next(iter(per.values()))[0]
        lines.append(f"| {rs0['label']} | {rs0['t']:.2f} s | {100 * (max(finest) - min(finest)) / ref:.2f} % | "
                     f"{100 * mesh:.2f} % | {100 * (max(records) - min(records)) / float(np.mean(records)):.2f} % | "
                     + (f"{100 * max(jits):.1f} % |" if jits else "- |"))
    return lines


def provenance(runs, command):
    """The run output's header (the machine is the solves'), then the host and revision that
    computed the packings (trajectories follow the host, so the packings are the artefacts')."""
    from ..io import run_output_header
    made = []
    for run in runs:
        cpu = json.loads(run.attrs.get("versions", "{}")).get("cpu", "an unrecorded CPU")
        made.append(f"{run.path.name} at {str(run.attrs.get('git_revision', 'unknown'))[:7]} on {cpu}")
    return [*run_output_header(command, [r.attrs.get("git_revision", "") for r in runs]),
            "The solves ran on the machine above; the packings come from " + "; ".join(made) + "."]


def snapshot_time(text):
    """An argparse type: a scaled time in s (>= 0) or 'end'."""
    if text == "end":
        return text
    try:
        if float(text) >= 0:
            return text
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"{text!r} is neither a time in s (>= 0) nor 'end'")


def main(argv=None):
    from ..config import load_profile
    from ..report.study import Run
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=Path("results/default/config.yaml"),
                    help="the profile the artefacts ran (the workflow writes it to results/<profile>/config.yaml)")
    ap.add_argument("--case", type=Path, nargs="+", default=[Path("results/default/cases/W0.15_gwl4_r0.h5")],
                    help="case artefacts of the profile's case: its run and mesh variants of it")
    ap.add_argument("--case-name", default="2", help="the profile's case the artefacts ran (default: 2)")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.5, 0.25, 0.125])
    ap.add_argument("--times", type=snapshot_time, nargs="+", default=["0", "3", "end"],
                    help="scaled times (s) of saved snapshots, or 'end' for each artefact's last (default: 0 3 end)")
    ap.add_argument("--out", type=Path, default=Path("results/default/inflow_mesh.md"))
    a = ap.parse_args(argv)
    factors = sorted(a.factors, reverse=True)
    _, rc = load_profile(a.config)
    runs = [Run(p) for p in a.case]
    for p, run in zip(a.case, runs):
        check_artefact(run, rc, p, a.case_name)
    by_artefact = {}
    with tempfile.TemporaryDirectory() as cache:
        cps = {}
        for f in factors:
            t0 = time.perf_counter()
            cps[f] = coupling_for(rc, a.case_name, runs[0].W_model, f, cache)
            print(f"mesh x{f:g}: {cps[f].n_cells} cells ({time.perf_counter() - t0:.1f} s to mesh)", flush=True)
        # Under the onset-flux inlet a run's inflow is its onset's, held: each packing is
        # solved with the onset's condition on a coupling of its own (see the table's note).
        onset = rc.seepage.top_boundary == "onset_flux"
        fresh = (lambda f: coupling_for(rc, a.case_name, runs[0].W_model, f, cache)) if onset else None
        for p, run in zip(a.case, runs):
            by_artefact[p.name] = solve_artefact(run, cps, factors, a.times, fresh)
    lines = ["# The fluid mesh's own error in the inflow (frozen packings)", "",
             *provenance(runs, _command(a)), "",
             f"Case {a.case_name}, particle_scale {rc.scene.particles.particle_scale:g}; each snapshot's packing "
             "held still and the seepage solved alone on every mesh (leakdem.studies.inflow_mesh). "
             "Deviation from the finest mesh; p and the converged inflow by Richardson extrapolation over the "
             f"three finest meshes, where they converge at an order in {ORDER_RANGE[0]:g}-{ORDER_RANGE[1]:g}. "
             "The coupled run's record: its own inflow at the snapshot's time (against the finest mesh on the "
             f"frozen packing) and its jitter about a quadratic trend within +-{JITTER_HALF_WINDOW:g} s."]
    if onset:
        lines += ["", "The profile's inlet is `onset_flux`: a run's inflow is the flux of its onset solve (the head "
                  "at the water table), held for the rest of the run, so the coupled run's record is that held "
                  "flux at every time, and its mesh error is the onset row's. Each later packing is solved here "
                  "with the onset's condition on a coupling of its own: its row is what the water table would "
                  "drive through that packing, and its mesh error is the mesh's error in the packing's "
                  "conductance, not in the run's inflow."]
    for p, run in zip(a.case, runs):
        mesh = run.config().get("seepage", {})
        lines += ["", f"## {p.name}", "",
                  f"Ran on cells of {mesh.get('cell_far_diameters', '?')} / {mesh.get('cell_defect_diameters', '?')} "
                  "mean diameters (far / at the defect).", ""]
        lines += artefact_table(by_artefact[p.name], a.times)
    if len(runs) > 1:
        lines += ["", "## The trajectory's part and the mesh's", ""]
        lines += parts_table(by_artefact, a.times)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {a.out}")
    return 0


def _command(a) -> str:
    return (f"python -m leakdem.studies.inflow_mesh --config {a.config} --case {' '.join(map(str, a.case))} "
            f"--case-name {a.case_name} --factors {' '.join(f'{f:g}' for f in a.factors)} --times {' '.join(a.times)} "
            f"--out {a.out}")


if __name__ == "__main__":
    raise SystemExit(main())
