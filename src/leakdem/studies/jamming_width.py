"""Jamming of the opening, by measurement: the opening width, in mean particle diameters,
below which arches stop the erosion of a dry bed.

    NUMBA_NUM_THREADS=1 python -m leakdem.studies.jamming_width [--ratios 1 1.5 2 ...]
        [--seeds 1 2 3 4 5] [--duration 2.0] [--out results/jamming]

Scene: the smoke profile's box (1.6 m x 0.8 m, pipe of 0.4 m diameter centred 0.3 m above
the bottom, so 0.3 m = 10 mean diameters of cover over the crown), disks at
particle_scale 2 (radii 12-18 mm, mean diameter d = 0.03 m), no water, the project's own
bed generation and case runner on an in-memory config. One bed per seed; every ratio W/d
runs on every bed with the opening W = ratio x d (scale_opening_with_particles false) for
``--duration`` seconds. About 6 CPU-minutes with the defaults (65 runs).

Verdict of one run, from its artefact:

- ``jammed``: no particle eroded over the last third of the run while at least half the
  sand that stood over the opening at the start (centres above the crown, within the
  opening's half-width of the pipe axis) is still there: an arch holds it;
- ``drained``: no erosion over the last third, and the column over the opening emptied:
  the pit reached its angle of repose, which is not a jam;
- ``flowing``: particles still eroding over the last third.

A ratio is ``jammed`` when every run at it jammed, ``flowing`` when none did, else
``mixed``. The ratio where jamming stops is the smallest one from which no run at that
ratio or any wider one jammed. "Mass above the pipe" is the bed's mass above the crown
level, the cover that can drain into the pipe.

Prints one line per run and a table per ratio; writes ``jamming.csv`` (per ratio),
``jamming_runs.csv`` (per run) and ``jamming_series.csv`` (eroded mass against time), each
row ending in the columns ``date``, ``revision`` and ``machine`` of the run
(``leakdem.io.run_output_fields``). Reads no input file: the beds are built in a temporary
folder and the scene is the in-memory config below.
"""
from __future__ import annotations

import argparse
import csv
import logging
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from ..config import RunConfig
from ..io import run_output_fields
from ..scenes.bed import generate_bed, load_bed_state, write_bed
from ..scenes.case import run_case

RATIOS = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0)
SCALE = 2.0
# The columns of the three CSV files; every row ends in PROVENANCE (run_output_fields).
KEYS = ["ratio", "runs", "jammed_runs", "eroded_mass", "eroded_fraction", "rate_last_third", "verdict"]
RUN_KEYS = ["ratio", "seed", "width_m", "eroded_count", "eroded_mass", "eroded_fraction", "rate_last_third",
            "column_start", "column_end", "verdict", "cpu_s"]
SERIES_KEYS = ["ratio", "seed", "t_s", "eroded_mass_kg_per_m"]
PROVENANCE = ["date", "revision", "machine"]


def base_config(duration: float, seed: int) -> dict:
    return {
        "geometry": {"width": 1.6, "height": 0.8, "pipe_x": 0.8, "pipe_z": 0.3, "pipe_diameter": 0.4},
        "particles": {"particle_scale": SCALE},
        "bed": {"expansion_steps": 5000, "max_steps": 100000, "stress_cell": 0.1,
                "porosity_tolerance": 0.01, "seed": seed},
        "leakage": {"duration": duration, "output_interval": duration / 40,
                    "checkpoint_interval": 1e3 * duration,  # no checkpoint: nothing to resume
                    "stress_cell": 0.1, "fabric_region": [0.3, 1.3, 0.3, 0.8],
                    "scale_opening_with_particles": False},
        "cases": {"dry": {"defect_width": 0.3, "gwl": 0.0}},
    }


def column_over_opening(x, z, geometry, width) -> int:
    """Particles whose centre lies above the crown within the opening's half-width."""
    return int(np.sum((np.abs(x - geometry.pipe_x) < 0.5 * width) & (z > geometry.crown)))


def one_run(cfg: dict, ratio: float, bed: Path, work: Path, mass_above: float) -> dict:
    run0 = RunConfig.from_dict(cfg)
    d = run0.scene.particles.mean_diameter
    width = ratio * d
    run = RunConfig.from_dict({**cfg, "cases": {"dry": {"defect_width": width, "gwl": 0.0}}})
    out = work / f"W{ratio:g}_seed{cfg['bed']['seed']}.h5"
    t0 = time.process_time()
    summary = run_case(run, "dry", bed, out, progress=False)
    cpu = time.process_time() - t0
    g = run.scene.geometry
    with h5py.File(out) as f:
        kind = f["removed/kind"][()]
        t_rm = f["removed/t"][()][kind == 1]
        m_rm = f["removed/mass"][()][kind == 1]
        snaps = sorted(f["snapshots"])
        col0 = column_over_opening(f["snapshots"][snaps[0]]["x"][()], f["snapshots"][snaps[0]]["z"][()], g, width)
        col1 = column_over_opening(f["snapshots"][snaps[-1]]["x"][()], f["snapshots"][snaps[-1]]["z"][()], g, width)
        series_t = f["series/t"][()]
        series_m = f["series/removed_mass"][()]
    t_end = summary["duration"]
    late = t_rm > 2.0 * t_end / 3.0
    rate_late = float(m_rm[late].sum()) / (t_end / 3.0)
    if late.any():
        verdict = "flowing"
    elif col1 >= 0.5 * col0:
        verdict = "jammed"
    else:
        verdict = "drained"
    return {"ratio": ratio, "seed": cfg["bed"]["seed"], "width_m": width, "eroded_count": int(kind.tolist().count(1)),
            "eroded_mass": float(m_rm.sum()), "eroded_fraction": float(m_rm.sum()) / mass_above,
            "rate_last_third": rate_late, "column_start": col0, "column_end": col1, "verdict": verdict,
            "cpu_s": cpu, "series_t": series_t, "series_m": series_m}


def summarise(runs: list[dict]) -> list[dict]:
    rows = []
    for ratio in sorted({r["ratio"] for r in runs}):
        rs = [r for r in runs if r["ratio"] == ratio]
        n_jam = sum(r["verdict"] == "jammed" for r in rs)
        verdict = "jammed" if n_jam == len(rs) else ("flowing" if n_jam == 0 else f"mixed {n_jam}/{len(rs)}")
        rows.append({"ratio": ratio, "runs": len(rs), "jammed_runs": n_jam,
                     "eroded_mass": float(np.mean([r["eroded_mass"] for r in rs])),
                     "eroded_fraction": float(np.mean([r["eroded_fraction"] for r in rs])),
                     "rate_last_third": float(np.mean([r["rate_last_third"] for r in rs])),
                     "verdict": verdict})
    return rows


def jam_stop_ratio(rows: list[dict]):
    """Smallest ratio from which no run at it or any wider ratio jammed (None: all jam)."""
    stop = None
    for row in sorted(rows, key=lambda r: r["ratio"], reverse=True):
        if row["jammed_runs"]:
            break
        stop = row["ratio"]
    return stop


def write_csvs(out: Path, runs: list[dict], rows: list[dict], stop, fields: dict | None = None) -> list[Path]:
    """Write ``jamming.csv`` (per ratio, with the ratio where jamming stops),
    ``jamming_runs.csv`` (per run) and ``jamming_series.csv`` (eroded mass against time)
    under ``out``; every row ends in ``date``, ``revision``, ``machine`` (``fields``, by
    default ``run_output_fields()``). Returns the three paths."""
    fields = run_output_fields() if fields is None else fields
    prov = [fields[k] for k in PROVENANCE]
    paths = [out / "jamming.csv", out / "jamming_runs.csv", out / "jamming_series.csv"]
    with open(paths[0], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(KEYS + ["jam_stops_at"] + PROVENANCE)
        for row in rows:
            w.writerow([row[k] for k in KEYS] + [stop] + prov)
    with open(paths[1], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(RUN_KEYS + PROVENANCE)
        for r in runs:
            w.writerow([r[k] for k in RUN_KEYS] + prov)
    with open(paths[2], "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(SERIES_KEYS + PROVENANCE)
        for r in runs:
            for t, m in zip(r["series_t"], r["series_m"]):
                w.writerow([r["ratio"], r["seed"], f"{t:.6g}", f"{m:.6g}"] + prov)
    return paths


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m leakdem.studies.jamming_width",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--ratios", type=float, nargs="+", default=list(RATIOS), help="openings W/d (-)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5], help="bed seeds (one bed each)")
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run")
    ap.add_argument("--out", type=Path, default=Path("results/jamming"))
    return ap


def main(argv=None) -> int:
    a = parser().parse_args(argv)
    # Each case below the configured jam ratio warns that it will jam: expected here.
    logging.getLogger("leakdem.scenes.case").setLevel(logging.ERROR)
    a.out.mkdir(parents=True, exist_ok=True)
    runs = []
    t_all = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for seed in a.seeds:
            cfg = base_config(a.duration, seed)
            scene = RunConfig.from_dict(cfg).scene
            sim, report = generate_bed(scene)
            bed = work / f"bed_seed{seed}.h5"
            write_bed(bed, sim, scene, report, raw_config=cfg)
            p = load_bed_state(bed).p
            a_ = p.alive
            mass_above = float(p.m[a_ & (p.z > scene.geometry.crown)].sum())
            print(f"bed seed {seed}: {int(a_.sum())} particles, {mass_above:.1f} kg/m above the crown", flush=True)
            for ratio in a.ratios:
                r = one_run(cfg, ratio, bed, work, mass_above)
                runs.append(r)
                print(f"  W/d {ratio:4.1f} seed {seed}: {r['eroded_count']:4d} eroded ({r['eroded_mass']:6.1f} kg/m), "
                      f"last third {r['rate_last_third']:6.1f} kg/m/s, column over the opening "
                      f"{r['column_start']} -> {r['column_end']}: {r['verdict']} ({r['cpu_s']:.1f} CPU s)", flush=True)
    rows = summarise(runs)
    stop = jam_stop_ratio(rows)
    print(f"\n{'W/d':>5}{'runs':>6}{'jammed':>8}{'eroded kg/m':>13}{'fraction':>10}{'rate kg/m/s':>13}  verdict")
    for row in rows:
        print(f"{row['ratio']:>5.1f}{row['runs']:>6}{row['jammed_runs']:>8}{row['eroded_mass']:>13.1f}"
              f"{row['eroded_fraction']:>10.3f}{row['rate_last_third']:>13.1f}  {row['verdict']}")
    print(f"jamming stops at W/d = {stop}" if stop is not None else "every ratio jammed at least once")
    print(f"{time.process_time() - t_all:.0f} CPU s in all")
    write_csvs(a.out, runs, rows, stop)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
