"""Time one seepage coupling update on the full leakage case.

Case: 8 m x 4 m box, GWL 4 m, defect W = 0.15 m, default mesh sizes,
146,000 particles (radii uniform in [6, 9] mm) filling the box outside the
pipe as a jittered hexagonal lattice thinned to a 2D porosity of about 0.16.
One update = porosity binning, Kozeny-Carman, FiPy solve, gradient and forces.
Positions are re-jittered between repeats so each solve sees a new K field
(the Krylov solver is warm-started from the previous head, as in a run).

share_of_case = t_update / (t_update + coupling_interval * t_dem_step): the
fraction of a coupled run spent in seepage.  Default t_dem_step = 0.0146 s
(146,000 particles at 10 million particle-steps per second); default
coupling interval 100 steps (the ``SeepageParams`` default, justified there).

Usage::

    python benchmarks/bench_seepage.py [--repeats 7] [--dem-step-seconds 0.0146]
        [--coupling-interval 100] [--solvers lu cg-amg] [--cache-dir DIR]
        [--porosity-method centre|area|kernel] [--kernel-diameters 4]

Measured (December 2026, one numba thread, LU, 146,000 particles, 8,294 cells, medians
of 7 updates, one session at load 4.6 on the two cores):

    centre:          update 0.064 s (porosity 0.019 s), share_of_case 0.042
    kernel, 2 d:     update 0.084 s (porosity 0.043 s), share_of_case 0.055
    kernel, 4 d:     update 0.085 s (porosity 0.049 s), share_of_case 0.055
    kernel, 8 d:     update 0.090 s (porosity 0.045 s), share_of_case 0.058

(At load 5-8 every figure was 2-4x larger: centre 0.25-0.27 s, kernel 4 d 0.29-0.36 s,
kernel 8 d 0.32 s; before the grid cap a 2 d kernel took 0.66 s.)  The kernel adds
0.02-0.03 s to an update: a deposit of about 100 grid rectangles per particle plus one
sparse product; its setup (grid-mesh overlaps) is done once per mesh.  share_of_case
divides by the nominal quiet-core DEM time (0.0146 s per step); the shares measured
inside whole cases are in the README.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np

from leakdem.seepage import SeepageCoupling, SeepageParams


def packing(n_particles, seed=0, width=8.0, height=4.0, xc=4.0, zc=1.0, rp=0.5):
    rng = np.random.default_rng(seed)
    d = 0.0155  # lattice spacing just above the largest diameter (18 mm) x 0.86
    xs, zs = [], []
    for j, zz in enumerate(np.arange(0.009, height - 0.009, d * np.sqrt(3) / 2)):
        xx = np.arange(0.009 + (j % 2) * d / 2, width - 0.009, d)
        xs.append(xx)
        zs.append(np.full_like(xx, zz))
    x, z = np.concatenate(xs), np.concatenate(zs)
    keep = np.hypot(x - xc, z - zc) > rp + 0.009
    x, z = x[keep], z[keep]
    if x.size < n_particles:
        raise SystemExit(f"lattice holds only {x.size} sites")
    pick = rng.choice(x.size, n_particles, replace=False)
    r = rng.uniform(0.006, 0.009, n_particles)
    return x[pick], z[pick], r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-particles", type=int, default=146_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--dem-step-seconds", type=float, default=0.0146)
    ap.add_argument("--coupling-interval", type=int, default=100)
    ap.add_argument("--solvers", nargs="+", default=["lu", "cg-amg"])
    ap.add_argument("--porosity-method", default="centre")
    ap.add_argument("--kernel-diameters", type=float, default=8.0)
    ap.add_argument("--cache-dir", default=os.path.join(tempfile.gettempdir(),
                                                         "leakdem_seepage_mesh"))
    a = ap.parse_args(argv)

    x0, z0, r = packing(a.n_particles)
    porosity = 1.0 - np.sum(np.pi * r**2) / (8.0 * 4.0 - np.pi * 0.25)
    rng = np.random.default_rng(1)
    try:
        import numba
        threads = numba.get_num_threads()
    except Exception:  # pragma: no cover
        threads = None
    print(f"# {a.n_particles} particles, 2D porosity {porosity:.3f}, numba threads {threads}")
    for solver in a.solvers:
        t0 = time.perf_counter()
        c = SeepageCoupling(SeepageParams(solver=solver, porosity_method=a.porosity_method,
                                          kernel_diameters=a.kernel_diameters,
                                          coupling_interval=a.coupling_interval),
                            a.cache_dir)
        t_setup = time.perf_counter() - t0
        c.update(x0, z0, r)  # warm-up: numba compile/cache load, FiPy first build
        times, parts = [], []
        for _ in range(a.repeats):
            x = x0 + rng.uniform(-1e-3, 1e-3, x0.size)
            z = z0 + rng.uniform(-1e-3, 1e-3, z0.size)
            t = time.perf_counter()
            c.update(x, z, r)
            times.append(time.perf_counter() - t)
            parts.append(c.timings)
        t_upd = statistics.median(times)
        share = t_upd / (t_upd + a.coupling_interval * a.dem_step_seconds)
        fl = c.boundary_fluxes()
        med = {k: statistics.median(p[k] for p in parts) for k in parts[0]}
        print(f"solver {solver}: setup (mesh + FiPy load) {t_setup:.2f} s; update median "
              f"{t_upd:.3f} s (min {min(times):.3f}, max {max(times):.3f}) over "
              f"{a.repeats}; parts " + ", ".join(f"{k} {v:.3f}" for k, v in med.items()))
        print(f"  n_cells {c.n_cells}, residual {c.solver.last_residual:.1e}, iterations "
              f"{c.solver.last_iterations}, mass imbalance {fl['imbalance']:.1e}, "
              f"share_of_case {share:.3f} at interval {a.coupling_interval} x "
              f"{a.dem_step_seconds} s")
        print(json.dumps(dict(name=f"seepage_update_{solver}", n_particles=a.n_particles,
                              n_cells=c.n_cells, seconds=round(t_upd, 4),
                              share_of_case=round(share, 4), solver=solver,
                              coupling_interval=a.coupling_interval,
                              dem_step_seconds=a.dem_step_seconds,
                              porosity_method=a.porosity_method,
                              kernel_diameters=a.kernel_diameters,
                              parts={k: round(v, 4) for k, v in med.items()})))


if __name__ == "__main__":
    main()
