"""LAMMPS and leakdem on the same bed, one machine, one sitting (``make bench`` runs it when
LAMMPS is installed): the disks of leakdem's scale-2 bench bed written as a LAMMPS data file
(``../shared/lammps-same-bed/bed2lammps.py``), LAMMPS timed with both pair styles on 1 core
and 2 MPI ranks, leakdem's static bed on 1 and 2 threads right after; one CSV row per
measurement with the date, machine and command (docs/runs/lammps_same_bed.csv).

    python benchmarks/lammps_same_bed.py --out docs/runs/lammps_same_bed.csv
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
INPUTS = REPO.parent / "shared" / "lammps-same-bed"
MODELS = {"model.in": ("pair granular hooke + linear_history + rolling sds", "yes"),
          "model_hooke.in": ("gran/hooke/history", "no")}


def _loop_seconds(text: str) -> float:
    times = re.findall(r"Loop time of ([0-9.eE+-]+)", text)
    if not times:
        raise RuntimeError("no 'Loop time' in LAMMPS's output:\n" + text[-2000:])
    return float(times[-1])  # the timed run, after the warm-up


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--inputs", type=Path, default=INPUTS, help="the LAMMPS inputs and bed2lammps.py")
    args = ap.parse_args(argv)
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    if lmp is None:
        print("lammps_same_bed: no LAMMPS (lmp) on the PATH", file=sys.stderr)
        return 2
    from leakdem.bench import bed_for_scale, run_benchmark
    from leakdem.io import git_revision, host_cpu
    bed = bed_for_scale(2.0, REPO / "results" / "bench")
    machine = f"{os.cpu_count()} cores, {host_cpu()['cpu']}"
    today, rev = datetime.date.today().isoformat(), git_revision()[:7]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "bed.data"
        subprocess.run([sys.executable, str(args.inputs / "bed2lammps.py"), str(bed), str(data)], check=True)
        n = next(int(ln.split()[0]) for ln in data.read_text().splitlines() if ln.strip().endswith(" atoms"))
        for model, (style, rolling) in MODELS.items():
            for cores in (1, 2):
                cmd = ([lmp] if cores == 1 else ["mpirun", "--allow-run-as-root", "-np", "2", lmp]) + [
                    "-in", "bench_same_bed.in", "-var", "data", str(data), "-var", "size", "coarse",
                    "-var", "nsteps", str(args.steps), "-var", "model", model]
                out = subprocess.run(cmd, cwd=args.inputs, capture_output=True, text=True,
                                     env=dict(os.environ, OMP_NUM_THREADS="1"), timeout=1800)
                if out.returncode:
                    raise RuntimeError(f"{' '.join(cmd)} failed:\n{out.stdout[-2000:]}{out.stderr[-2000:]}")
                rate = n * args.steps / _loop_seconds(out.stdout) / 1e6
                shown = ("OMP_NUM_THREADS=1 lmp" if cores == 1 else "mpirun --allow-run-as-root -np 2 lmp") + \
                    f" -in bench_same_bed.in -var data bed.data -var size coarse -var nsteps {args.steps} -var model {model}"
                rows.append({"code": "LAMMPS", "pair_style": style, "rolling_resistance": rolling, "particles": n,
                             "cores": cores, "mparticle_steps_per_s": f"{rate:.2f}", "command": shown})
    for rec in run_benchmark(2.0, threads=(1, 2), steps=args.steps, cache_dir=REPO / "results" / "bench"):
        if rec.get("name") == "dem_static":
            rows.append({"code": "leakdem", "pair_style": "PFC linear + rrlinear (leakdem bench static bed)",
                         "rolling_resistance": "yes", "particles": rec["n_particles"], "cores": rec["threads"],
                         "mparticle_steps_per_s": f"{rec['particle_steps_per_s'] / 1e6:.2f}",
                         "command": f"leakdem bench --scale 2 --steps {args.steps}"})
    cols = ["date", "machine", "revision", "code", "pair_style", "rolling_resistance", "particles", "cores",
            "mparticle_steps_per_s", "command"]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({"date": today, "machine": machine, "revision": rev, **r})
    print(f"lammps_same_bed: wrote {args.out} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
