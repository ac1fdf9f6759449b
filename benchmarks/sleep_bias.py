"""Sleeping bodies against sleep off, by measurement: how far the sleep thresholds move a
draining bed, and the unbalanced force a sleeping body is left holding.

    NUMBA_NUM_THREADS=1 python benchmarks/sleep_bias.py [--seeds 1 2 3]
        [--factors 0.25 0.5 1 2] [--duration 1.5] [--opening 0.22]

Scene: a 1.2 m x 0.8 m box around a closed pipe of 0.3 m diameter centred 0.2 m above the
bottom, disks at particle_scale 1.5 (radii 9-13.5 mm, mean diameter 22.5 mm, about 1800
disks), the project's own bed generation (``generate_bed``) on an in-memory config, one
bed per seed. Each run opens an opening of ``--opening`` m (10 mean diameters) at the
crown, switches local damping off as the leakage stage does, and drains the dry bed for
``--duration`` s: sleep off, sleep off with one disk moved by 1 nm (the noise: the same
packing, a different trajectory), and sleep on at each factor x the package's default
thresholds (``dem.sleep_displacement`` 1e-3 and ``dem.sleep_force`` 0.05 times the factor,
``dem.sleep_dwell`` 0.05 s kept). About 4 CPU-minutes with the defaults.

Measured per run, at the end: the removed mass (kg/m) and the mean surface settlement (m,
the top of the highest disk in each of 24 columns, against the start); over the run: the
mean fraction of disks asleep, and the unbalanced force a sleeping disk carries, ``|F| /
m g`` of every asleep disk at every 0.1 s sample (its net force: contacts, gravity,
external; an asleep disk's stored net force is its current one, the kernel skips it only
while nothing about it changes). That force is what holds it in place: awake, it would
accelerate at ``|F| / m`` (docs/runs/sleep_bias.md).

Prints one line per run and the deviation table: per factor, the mean over seeds of the
relative deviation from sleep off and the largest single one; the noise floor is the same
for the 1 nm run.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from leakdem.config import SceneConfig
from leakdem.dem import Simulation, kernels
from leakdem.dem.sleep import SleepPolicy
from leakdem.scenes.bed import generate_bed

WIDTH = 1.2
SCENE = {"geometry": {"width": WIDTH, "height": 0.8, "pipe_x": 0.6, "pipe_z": 0.2, "pipe_diameter": 0.3},
         "particles": {"particle_scale": 1.5},
         "bed": {"stress_cell": 0.1, "porosity_tolerance": 0.02}}
DEFAULT = SleepPolicy(enabled=True)
NOISE = "noise"


def surface(sim, n_cols=24):
    p = sim.p
    a = p.alive
    col = np.clip((p.x[a] / WIDTH * n_cols).astype(int), 0, n_cols - 1)
    top = np.zeros(n_cols)
    np.maximum.at(top, col, p.z[a] + p.r[a])
    return top


def drain(bed: Path, factor, duration, opening, sample=0.1):
    """One run; ``factor`` 0: sleep off, ``NOISE``: sleep off with one disk moved 1 nm."""
    sim = Simulation.load_checkpoint(bed)
    if factor == NOISE:
        sim.p.x[0] += 1e-9
    sim.set_local_damping(0.0)
    sim.set_pipe_openings("pipe", [(opening, 0.0)])
    if factor not in (0, NOISE):
        sim.set_sleep(SleepPolicy(enabled=True, displacement=DEFAULT.displacement * factor,
                                  force=DEFAULT.force * factor, dwell=DEFAULT.dwell))
    sim.reset_clock()
    sim.removed = {k: [] for k in sim.removed}
    top0 = surface(sim)
    every = int(round(sample / sim.dt))
    asleep_frac, held = [], []
    t0 = time.process_time()
    for _ in range(int(round(duration / sample))):
        sim.run(every)
        p = sim.p
        asleep = p.alive & (p.motion == kernels.ASLEEP)
        asleep_frac.append(asleep.sum() / sim.n_alive)
        held.append(np.hypot(p.fx[asleep], p.fz[asleep]) / (p.m[asleep] * 9.81))
    held = np.concatenate(held)
    return {"cpu_s": time.process_time() - t0, "mass": float(np.sum(sim.removed["mass"])),
            "settlement": float(np.mean(top0 - surface(sim))), "asleep": float(np.mean(asleep_frac)),
            "held_median": float(np.median(held)) if held.size else 0.0,
            "held_p99": float(np.percentile(held, 99)) if held.size else 0.0,
            "held_max": float(held.max()) if held.size else 0.0}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--factors", type=float, nargs="+", default=[0.25, 0.5, 1.0, 2.0])
    ap.add_argument("--duration", type=float, default=1.5, help="s of drainage per run")
    ap.add_argument("--opening", type=float, default=0.22, help="opening width (m)")
    args = ap.parse_args(argv)
    runs = [0, NOISE] + args.factors
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for seed in args.seeds:
            cfg = SceneConfig.from_dict({**SCENE, "bed": {**SCENE["bed"], "seed": seed}})
            sim, _ = generate_bed(cfg)
            bed = Path(tmp) / f"bed_{seed}.h5"
            sim.save_checkpoint(bed)
            for f in runs:
                r = res[(seed, f)] = drain(bed, f, args.duration, args.opening)
                name = "off" if f == 0 else ("off, 1 nm" if f == NOISE else f"x{f:g}")
                print(f"seed {seed} {name:10s} cpu {r['cpu_s']:5.1f} s  removed {r['mass']:7.2f} kg/m  "
                      f"settlement {r['settlement']:.4f} m  asleep {r['asleep']:.2f}  |F|/mg held: median "
                      f"{r['held_median']:.2f} p99 {r['held_p99']:.2f} max {r['held_max']:.2f}", flush=True)
    print()
    print("| run | removed mass: mean dev | largest | settlement: mean dev | largest | asleep | CPU s "
          "| held \\|F\\|/mg p99 | max |")
    print("|---|---|---|---|---|---|---|---|---|")
    for f in runs[1:]:
        dm = [res[(s, f)]["mass"] / res[(s, 0)]["mass"] - 1.0 for s in args.seeds]
        ds = [res[(s, f)]["settlement"] / res[(s, 0)]["settlement"] - 1.0 for s in args.seeds]
        big = lambda d: max(d, key=abs)  # noqa: E731
        name = "off, 1 nm (noise)" if f == NOISE else f"x{f:g}"
        cpu = np.mean([res[(s, f)]["cpu_s"] for s in args.seeds])
        cpu0 = np.mean([res[(s, 0)]["cpu_s"] for s in args.seeds])
        print(f"| {name} | {100 * np.mean(dm):+.1f} % | {100 * big(dm):+.1f} % | {100 * np.mean(ds):+.1f} % | "
              f"{100 * big(ds):+.1f} % | {np.mean([res[(s, f)]['asleep'] for s in args.seeds]):.2f} | "
              f"{cpu:.1f} ({cpu / cpu0:.2f} x off) | "
              f"{max(res[(s, f)]['held_p99'] for s in args.seeds):.2f} | "
              f"{max(res[(s, f)]['held_max'] for s in args.seeds):.2f} |")


if __name__ == "__main__":
    main()
