"""Case 2 throughput: wall time, particle-steps per second and the share of contacts
(DEM), seepage and measurements, over a short stretch of the leakage stage.

    python benchmarks/bench_case.py --scale 2 1 --seconds 0.5

Prints one JSON line per scale (fields name, particle_scale, n_particles, threads, steps,
seconds, particle_steps_per_s, share_dem, share_seepage, share_measure,
full_case_hours_estimate) and a table. The bed comes from the DEM benchmark's cache
(``leakdem bench`` makes it).
"""
from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import h5py
import numba

from leakdem.bench import bed_for_scale
from leakdem.config import RunConfig
from leakdem.scenes.case import run_case


def bench_case(scale: float, seconds: float, threads: int, cache_dir: str):
    bed = bed_for_scale(scale, cache_dir)
    raw = {"particles": {"particle_scale": scale},
           "leakage": {"duration": seconds, "output_interval": seconds / 5,
                       "checkpoint_interval": 10 * seconds},
           "cases": {"2": {"defect_width": 0.15, "gwl": 4.0}}}
    run = RunConfig.from_dict(raw)
    numba.set_num_threads(threads)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "case2.h5"
        t0 = time.perf_counter()
        summary = run_case(run, "2", bed, out, progress=False)
        wall = time.perf_counter() - t0
        with h5py.File(out) as f:
            timings = json.loads(f.attrs["timings_json"])
            n = int(f["snapshots/00/x"].shape[0])
    run_time = sum(timings.values())
    steps = summary["steps"]
    full = RunConfig.from_dict({"particles": {"particle_scale": scale}}).duration()
    rec = {
        "name": "case2", "particle_scale": scale, "n_particles": n, "threads": threads,
        "steps": steps, "seconds": round(wall, 2), "simulated_s": round(summary["duration"], 4),
        "particle_steps_per_s": round(n * steps / run_time),
        "share_dem": round(timings["dem"] / run_time, 3),
        "share_seepage": round(timings["seepage"] / run_time, 3),
        "share_measure": round((timings["measure"] + timings["checkpoint"]) / run_time, 3),
        "full_case_hours_estimate": round(run_time / summary["duration"] * full / 3600, 2),
    }
    return rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, nargs="+", default=[2.0, 1.0])
    ap.add_argument("--seconds", type=float, default=0.5, help="simulated seconds per measurement")
    ap.add_argument("--threads", type=int, nargs="+", default=[2])
    ap.add_argument("--cache-dir", default="results/bench")
    a = ap.parse_args()
    recs = []
    for scale in a.scale:
        for th in a.threads:
            rec = bench_case(scale, a.seconds, th, a.cache_dir)
            print(json.dumps(rec), flush=True)
            recs.append(rec)
    print(f"{'scale':>6}{'N':>8}{'thr':>4}{'steps':>8}{'wall s':>8}{'Mps/s':>7}{'dem':>6}{'seep':>6}{'meas':>6}{'full case h':>12}")
    for r in recs:
        print(f"{r['particle_scale']:>6g}{r['n_particles']:>8}{r['threads']:>4}{r['steps']:>8}{r['seconds']:>8.1f}"
              f"{r['particle_steps_per_s'] / 1e6:>7.2f}{r['share_dem']:>6.2f}{r['share_seepage']:>6.2f}"
              f"{r['share_measure']:>6.2f}{r['full_case_hours_estimate']:>12.2f}")


if __name__ == "__main__":
    main()
