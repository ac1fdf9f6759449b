"""Throughput of a scene with a few thousand fixed disks against the same scene free.

The settled bench bed of the paper's box (``leakdem bench`` caches it; scale 2, about
36,000 disks) is stepped as it is, and with its lowest ``--fixed`` disks fixed (a rough
floor of disks instead of walls). Variants alternate within each repeat, one thread, so a
load change on a shared machine hits both alike; the best CPU time of the repeats is
reported. Effective throughput counts every living disk, fixed ones included.

    python benchmarks/bench_fixed.py --fixed 3000 --steps 1500 --repeats 3
"""
from __future__ import annotations

import argparse
import json
import time

import numba
import numpy as np

from leakdem.bench import bed_for_scale
from leakdem.scenes.bed import load_bed_state


def _variant(path, n_fixed, steps):
    sim = load_bed_state(path)
    sim.set_local_damping(0.0)
    if n_fixed:
        low = np.argsort(sim.p.z)[:n_fixed]
        mask = np.zeros(len(sim.p), bool)
        mask[low] = True
        sim.fix(mask)
    sim.run(50)  # compile and warm outside the timing
    c0, t0 = time.process_time(), time.perf_counter()
    sim.run(steps)
    return time.process_time() - c0, time.perf_counter() - t0, sim.n_alive, sim.n_awake


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=2.0)
    ap.add_argument("--fixed", type=int, default=3000, help="disks fixed (the lowest ones)")
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cache-dir", default="results/bench")
    a = ap.parse_args(argv)
    numba.set_num_threads(1)
    path = bed_for_scale(a.scale, a.cache_dir)
    runs = {"free": [], "fixed": []}
    for _ in range(a.repeats):
        for name, k in (("free", 0), ("fixed", a.fixed)):
            runs[name].append(_variant(path, k, a.steps))
    out = {}
    for name, rs in runs.items():
        cpu = min(r[0] for r in rs)
        n = rs[0][2]
        out[name] = {"name": name, "n_particles": n, "integrated": rs[0][3], "steps": a.steps, "threads": 1,
                     "cpu_seconds": [round(r[0], 3) for r in rs], "wall_seconds": [round(r[1], 3) for r in rs],
                     "particle_steps_per_s": round(n * a.steps / cpu)}
        print(json.dumps(out[name]))
    ratio = out["fixed"]["particle_steps_per_s"] / out["free"]["particle_steps_per_s"]
    print(f"{a.fixed} fixed of {out['free']['n_particles']} disks: effective throughput "
          f"{out['fixed']['particle_steps_per_s'] / 1e6:.2f} vs {out['free']['particle_steps_per_s'] / 1e6:.2f} "
          f"M particle-steps/s free (x{ratio:.3f})")


if __name__ == "__main__":
    main()
