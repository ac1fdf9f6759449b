"""DEM throughput benchmarks on a settled bed of the paper's box.

``run_benchmark``: the leakage-stage step, static and flowing; one JSON line per
measurement with ``name, n_particles, threads, steps, seconds, cpu_seconds,
particle_steps_per_s, cpu_particle_steps_per_s, contacts_per_particle, rebuilds,
peak_rss_mb``.

``run_leakage_benchmark``: a whole leakage case (case 2: W 15 cm, GWL 4 m, seepage on)
for a fixed simulated time from the bed; effective throughput = all living disks x steps /
wall time (whole case and DEM alone), the results at the end, and peak memory.
"""
from __future__ import annotations

import json
import math
import resource
import sys
import time
from pathlib import Path

import numba

from .config import SceneConfig
from .scenes.bed import generate_bed, load_bed_state, write_bed


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def expected_particles(cfg: SceneConfig) -> float:
    """Disks in the paper's box at the config's scale: solid area over the mean disk area
    (the estimate the workflow sizes its jobs with, workflow/rules/common.smk)."""
    g, p = cfg.geometry, cfg.particles
    a, b = p.radius_range
    area = (g.width * g.height - math.pi * g.pipe_radius ** 2) * (1.0 - cfg.bed.porosity)
    return area / (math.pi * (a * a + a * b + b * b) / 3.0)


def expected_bed_seconds(cfg: SceneConfig) -> float:
    """Rough wall time of generating the bed on two cores: measured 28 s at 17,000 disks
    and 622 s at 146,000 (README, "Bed and shear"), ~N^1.5."""
    return 30.0 * (expected_particles(cfg) / 17000.0) ** 1.5 * 0.8 / cfg.dem.timestep_safety


def _minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60.0:.0f} min"


def bed_for_scale(scale: float, cache_dir: Path, seed: int = 1, announce=None):
    """A settled bed at ``particle_scale = scale``, generated once and cached.

    Generating one takes minutes (about 10 at the paper's scale), so it is announced
    first through ``announce`` (default: a line on stderr)."""
    path = Path(cache_dir) / f"bench_bed_scale{scale:g}_seed{seed}.h5"
    if not path.exists():
        cfg = SceneConfig.from_dict({"particles": {"particle_scale": scale}, "bed": {"seed": seed}})
        say = announce or (lambda msg: print(msg, file=sys.stderr, flush=True))
        say(f"bench: no settled bed cached for particle_scale {scale:g} in {path.parent}/: generating "
            f"one first (~{expected_particles(cfg):,.0f} disks, the paper's 8 m x 4 m box with the pipe; "
            f"about {_minutes(expected_bed_seconds(cfg))} on two cores, once; cached as {path.name}, "
            f"later runs start timing at once)")
        t0 = time.perf_counter()
        sim, report = generate_bed(cfg)
        write_bed(path, sim, cfg, report)
        say(f"bench: bed for particle_scale {scale:g} generated in {_minutes(time.perf_counter() - t0)}")
    return path


def _time_steps(sim, steps: int):
    rebuilds0 = sim.n_rebuilds
    t0 = time.perf_counter()
    c0 = time.process_time()
    n0 = sim.n_alive
    sim.run(steps)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    n = 0.5 * (n0 + sim.n_alive)
    return wall, cpu, n, sim.n_rebuilds - rebuilds0


def run_benchmark(scale: float, threads=(1, 2), steps: int = 2000, cache_dir="results/bench",
                  opening: float = 0.4, warmup_flow: int = 3000, emit=print):
    """Time static and flowing leakage-stage steps; returns the list of records."""
    path = bed_for_scale(scale, cache_dir)
    records, before = [], numba.get_num_threads()
    for nthreads in threads:
        numba.set_num_threads(nthreads)
        for name in ("static", "flowing"):
            sim = load_bed_state(path)
            sim.set_local_damping(0.0)
            if name == "flowing":
                sim.set_pipe_opening("pipe", opening)
                sim.run(warmup_flow)
            else:
                sim.run(50)  # compile and warm caches outside the timing
            c = sim.contacts()
            cpp = (2 * len(c) + c.wall_p.size) / max(1, sim.n_alive)
            wall, cpu, n, rebuilds = _time_steps(sim, steps)
            rec = {
                "name": f"dem_{name}", "particle_scale": scale, "n_particles": int(round(n)),
                "threads": nthreads, "steps": steps, "seconds": round(wall, 4),
                "cpu_seconds": round(cpu, 4),
                "particle_steps_per_s": round(n * steps / wall),
                "cpu_particle_steps_per_s": round(n * steps / cpu),
                "contacts_per_particle": round(cpp, 3), "rebuilds": rebuilds,
                "removed": int(len(sim.removed["id"])),
                "peak_rss_mb": round(_peak_rss_mb(), 1),
            }
            records.append(rec)
            emit(json.dumps(rec))
    numba.set_num_threads(before)
    return records


def _leakage_run(scale: float, duration: float, bed_path: Path, out_dir: Path, threads: int):
    """Case 2 of the default geometry on the cached bench bed (Table 2 material, seed 1);
    returns the simulation at the end, the CPU seconds and the artefact's path."""
    from .config import RunConfig
    from .scenes.case import CaseRun
    run = RunConfig.from_dict({
        "profile": "bench", "particles": {"particle_scale": scale},
        "leakage": {"duration": duration, "output_interval": 0.05, "checkpoint_interval": 1e9,
                    "snapshots": 4, "stress_cell": 0.4, "scale_opening_with_particles": True},
        "cases": {"2": {"defect_width": 0.15, "gwl": 4.0}}})
    numba.set_num_threads(threads)
    out = out_dir / f"leak_scale{scale:g}.h5"
    c0 = time.process_time()
    case = CaseRun(run, "2", bed_path, out, work_dir=out_dir / f"leak_scale{scale:g}.work", progress=False)
    case.execute()
    return case.sim, time.process_time() - c0, out


def run_leakage_benchmark(scale: float = 2.0, duration: float = 1.0, threads: int = 2,
                          cache_dir="results/bench", emit=print):
    """Time case 2 for ``duration`` simulated seconds from the cached bench bed; returns
    the record."""
    import h5py
    path = bed_for_scale(scale, cache_dir)
    out_dir = Path(cache_dir) / "leakage"
    out_dir.mkdir(parents=True, exist_ok=True)
    before = numba.get_num_threads()
    t0 = time.perf_counter()
    sim, cpu, out = _leakage_run(scale, duration, path, out_dir, threads)
    wall = time.perf_counter() - t0
    numba.set_num_threads(before)
    with h5py.File(out, "r") as f:
        ser = {k: f["series"][k][()] for k in ("removed_mass", "max_settlement", "pit_width", "peak_szz")}
        dem_s = float(json.loads(f.attrs["timings_json"])["dem"])  # every case artefact has its timings
    rec = {
        "name": "leakage", "particle_scale": scale,
        "n_particles": int(sim.p.alive.size), "threads": threads, "simulated_s": duration,
        "steps": int(sim.step), "seconds": round(wall, 2), "cpu_seconds": round(cpu, 2),
        "dem_seconds": round(dem_s, 2),
        "particle_steps": int(sim.particle_steps), "rebuilds": int(sim.n_rebuilds),
        "particle_steps_per_s": round(sim.particle_steps / wall),
        "dem_particle_steps_per_s": round(sim.particle_steps / dem_s),
        "removed_mass": round(float(ser["removed_mass"][-1]), 3),
        "max_settlement": round(float(ser["max_settlement"][-1]), 4),
        "pit_width": round(float(ser["pit_width"][-1]), 3),
        "peak_szz": round(float(ser["peak_szz"][-1]), 1),
        "peak_rss_mb": round(_peak_rss_mb(), 1),
    }
    emit(json.dumps(rec))
    return rec


def format_table(records) -> str:
    head = f"{'case':<14}{'N':>8}{'thr':>4}{'steps':>7}{'wall s':>8}{'Mps/s wall':>11}{'Mps/s cpu':>10}{'cont/p':>7}{'rebuilds':>9}{'RSS MB':>8}"
    rows = [head]
    for r in records:
        rows.append(f"{r['name']:<14}{r['n_particles']:>8}{r['threads']:>4}{r['steps']:>7}{r['seconds']:>8.2f}"
                    f"{r['particle_steps_per_s'] / 1e6:>11.2f}{r['cpu_particle_steps_per_s'] / 1e6:>10.2f}"
                    f"{r['contacts_per_particle']:>7.2f}{r['rebuilds']:>9}{r['peak_rss_mb']:>8.0f}")
    return "\n".join(rows)


if __name__ == "__main__":  # pragma: no cover
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--scale", type=float, default=2.0)
    ap.add_argument("--steps", type=int, default=2000)
    a = ap.parse_args()
    recs = run_benchmark(a.scale, steps=a.steps)
    print(format_table(recs))
