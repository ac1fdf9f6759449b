"""Throughput cost of the scene API: a settled box stepped plainly, with a wall schedule
whose actions lie outside the timed stretch (its observer still called every ``every``
steps), and with extra switched-off walls in the scene.

    python benchmarks/bench_scene_api.py --steps 4000 --repeats 5

Prints one JSON line per variant (name, particles, steps, every, the best and all wall
and CPU seconds, particle_steps_per_s at the best CPU time, its ratio to plain) and a
table. Variants alternate within each repeat, so a load change on a shared machine hits
them alike; the best of the repeats and the CPU time (one thread) are what a busy machine
leaves least disturbed.
"""
from __future__ import annotations

import argparse
import copy
import json
import time

import numba
import numpy as np

from leakdem.dem import ContactModel, Particles, Simulation, Walls
from leakdem.dem.packing import lattice_fill
from leakdem.dem.scene import WallSchedule


def settled_box(extra_walls: int, seed=1):
    rng = np.random.default_rng(seed)
    x, z, r = lattice_fill(0.0, 0.6, 0.0, 0.35, 0.0045, 0.0055, rng)
    w = Walls()
    w.add_segment("floor", 0.0, 0.0, 0.6, 0.0)
    w.add_segment("left", 0.0, 0.0, 0.0, 0.8)
    w.add_segment("right", 0.6, 0.0, 0.6, 0.8)
    for k in range(extra_walls):
        w.add_segment(f"spare_{k}", 0.01 * k, 0.0, 0.01 * k + 0.01, 0.0)
    sim = Simulation(Particles.create(x, z, r, 2650.0), w, ContactModel(e_star=5e6), local_damping=0.7)
    for k in range(extra_walls):
        sim.set_wall_active(f"spare_{k}", False)
    sim.run(3000)
    sim.set_local_damping(0.0)
    return sim


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--every", type=int, default=50, help="the schedule's observer interval (steps)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    base = settled_box(0)
    spare = settled_box(20)

    def plain(sim):
        sim.run(args.steps)

    def scheduled(sim):
        far = sim.time + 10.0  # after the timed stretch: only the observer's cost is timed
        sched = WallSchedule(WallSchedule.move("floor", (0.0, -0.001), far, far + 1.0)
                             + [(far + 2.0, ("deactivate", "left"))], every=args.every)
        sim.run(args.steps, observers=[sched.observer(sim)])

    variants = {"plain": (base, plain), "scheduled": (base, scheduled), "20 inactive walls": (spare, plain)}
    for sim, fn in variants.values():  # compile and warm up
        fn(copy.deepcopy(sim))
    times = {k: [] for k in variants}
    cpu = {k: [] for k in variants}
    for _ in range(args.repeats):
        for name, (sim, fn) in variants.items():
            s = copy.deepcopy(sim)
            t0, c0 = time.perf_counter(), time.process_time()
            fn(s)
            times[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
    ref = min(cpu["plain"])
    rows = []
    for name, (sim, _) in variants.items():
        best = min(cpu[name])
        rec = {"name": name, "particles": len(sim.p), "steps": args.steps, "every": args.every,
               "threads": args.threads, "best_wall_s": round(min(times[name]), 4),
               "all_wall_s": [round(t, 4) for t in times[name]], "best_cpu_s": round(best, 4),
               "all_cpu_s": [round(t, 4) for t in cpu[name]],
               "particle_steps_per_s": round(len(sim.p) * args.steps / best), "ratio_to_plain": round(best / ref, 4)}
        print(json.dumps(rec))
        rows.append(rec)
    print(f"{'variant':<20}{'particles':>10}{'M p-steps/s (CPU)':>19}{'CPU / plain':>13}{'best wall s':>13}")
    for r in rows:
        print(f"{r['name']:<20}{r['particles']:>10}{r['particle_steps_per_s'] / 1e6:>19.2f}"
              f"{r['ratio_to_plain']:>13.3f}{r['best_wall_s']:>13.3f}")


if __name__ == "__main__":
    main()
