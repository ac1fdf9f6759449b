"""Mesh convergence of the seepage coupling at a fixed kernel width (issue 12).

Builds variants of the convergence study's baseline (case 2 of a profile, by default at
particle_scale 5 so one run costs a minute or two of one core): porosity method
``centre`` or ``kernel`` (at one or more kernel widths) times mesh factors, all on one bed,
runs them one at a time with ``leakdem bed`` / ``leakdem case`` and tabulates eroded mass,
max settlement, pit width and the inflow at the end of each run.

Usage::

    python benchmarks/mesh_convergence.py --out-dir /tmp/meshconv [--particle-scale 5]
        [--mesh-factors 1 0.5 0.25] [--kernels 2 4 6] [--centre] [--replicates 1 2]
        [--table-only]

Runs whose artefact exists are not repeated; ``--table-only`` only tabulates.
"""
from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import yaml

from leakdem.studies.convergence import ConvergenceConfig, plan_variants, read_run

ROOT = Path(__file__).resolve().parents[1]


def base_config(profile: Path, particle_scale: float) -> dict:
    from snakemake.utils import validate
    cfg = yaml.safe_load(profile.read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    validate(cfg, str(ROOT / "workflow/schemas/config.schema.yaml"))
    conv = ConvergenceConfig.from_dict(cfg["convergence"])
    base = plan_variants(cfg, conv)["base"].config
    base = copy.deepcopy(base)
    base["particles"]["particle_scale"] = float(particle_scale)
    return base, conv.case


def variant(base, method, kernel, factor):
    cfg = copy.deepcopy(base)
    sp = cfg["seepage"]
    sp["porosity_method"] = method
    if kernel is not None:
        sp["kernel_diameters"] = float(kernel)
    for k in ("cell_far_diameters", "cell_defect_diameters"):
        sp[k] = base["seepage"][k] * float(factor)
    return cfg


def inflow(path):
    """Inflow through the water table (m^2/s) at the start (the static bed) and the end."""
    with h5py.File(path, "r") as f:
        q = f["series"]["inflow"][:]
    return float(q[0]), float(q[-1])


def run(cmd, log):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    t = time.time()
    with open(log, "w") as fh:
        subprocess.run(cmd, check=True, stdout=fh, stderr=subprocess.STDOUT, env=env)
    return time.time() - t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default=str(ROOT / "config/config.yaml"))
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--particle-scale", type=float, default=5.0)
    ap.add_argument("--mesh-factors", type=float, nargs="+", default=[1.0, 0.5, 0.25])
    ap.add_argument("--kernels", type=float, nargs="*", default=[4.0])
    ap.add_argument("--centre", action="store_true", help="also run the centre method")
    ap.add_argument("--replicates", type=int, nargs="*", default=[],
                    help="replicate indices (> 0) of the first kernel at mesh factor 1")
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    (out / "configs").mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(exist_ok=True)
    base, case = base_config(Path(a.profile), a.particle_scale)
    leakdem = [sys.executable, "-m", "leakdem.cli"]

    plan = []  # (name, method, kernel, factor, replicate)
    if a.centre:
        plan += [(f"centre-m{f:g}", "centre", None, f, 0) for f in a.mesh_factors]
    for k in a.kernels:
        plan += [(f"kernel{k:g}-m{f:g}", "kernel", k, f, 0) for f in a.mesh_factors]
    for rep in a.replicates:
        k = a.kernels[0] if a.kernels else None
        m = "kernel" if a.kernels else "centre"
        plan.append((f"{m}{'' if k is None else format(k, 'g')}-m1-rep{rep}", m, k, 1.0, rep))

    bed = out / "bed.h5"
    bed_cfg = out / "configs" / "bed.yaml"
    bed_cfg.write_text(yaml.safe_dump(json.loads(json.dumps(base)), sort_keys=False))
    if not bed.exists() and not a.table_only:
        w = run(leakdem + ["bed", "--config", str(bed_cfg), "--out", str(bed)],
                out / "logs" / "bed.log")
        print(f"bed: {w:.0f} s", flush=True)
    rows = []
    for name, method, kernel, factor, rep in plan:
        path = out / f"{name}.h5"
        cfgp = out / "configs" / f"{name}.yaml"
        cfgp.write_text(yaml.safe_dump(json.loads(json.dumps(variant(base, method, kernel, factor))),
                                       sort_keys=False))
        if not path.exists() and not a.table_only:
            cmd = leakdem + ["case", "--config", str(cfgp), "--bed", str(bed), "--case", case,
                             "--threads", "1", "--work-dir", str(out / "work" / name),
                             "--out", str(path)]
            if rep:
                cmd += ["--replicate", str(rep)]
            w = run(cmd, out / "logs" / f"{name}.log")
            print(f"{name}: {w:.0f} s", flush=True)
        if path.exists():
            r = read_run(path)
            r.update(name=name, method=method, kernel=kernel, factor=factor, replicate=rep,
                     inflow0=inflow(path)[0], inflow=inflow(path)[1])
            rows.append(r)
    if not rows:
        return
    print(f"\n# case {case}, particle_scale {a.particle_scale:g}; end of run")
    print("| run | method | kernel (d) | mesh factor | eroded mass (kg/m) | max settlement (m) "
          "| pit width (m) | inflow at start (m^2/s) | inflow at end (m^2/s) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['method']} | {'' if r['kernel'] is None else format(r['kernel'], 'g')} "
              f"| {r['factor']:g} | {r['removed_mass']:.1f} | {r['max_settlement']:.3f} "
              f"| {r['pit_width']:.2f} | {r['inflow0']:.2f} | {r['inflow']:.3g} | {r['wall_seconds']:.0f} |")
    (out / "table.json").write_text(json.dumps(rows, indent=1, default=float))
    # Deviation of each run from the finest mesh of its method and kernel, and the noise
    # floor (range over mean) of the realisations at mesh factor 1.
    keys = [("removed_mass", "eroded mass"), ("max_settlement", "settlement"),
            ("pit_width", "pit width"), ("inflow0", "inflow at start"), ("inflow", "inflow at end")]
    reps = [r for r in rows if r["factor"] == 1.0 and (r["replicate"] or f"{r['name']}-rep1"
                                                      in {q["name"] for q in rows})]
    if len(reps) >= 2:
        print(f"\nnoise floor ({len(reps)} realisations of {reps[0]['name']}): " + ", ".join(
            f"{lab} {100 * (max(q[k] for q in reps) - min(q[k] for q in reps)) / abs(np.mean([q[k] for q in reps])):.1f} %"
            for k, lab in keys))
    print("\n| run | " + " | ".join(f"{lab} dev" for _, lab in keys) + " |")
    print("|---|" + "---|" * len(keys))
    for r in rows:
        if r["replicate"]:
            continue
        fam = [q for q in rows if q["method"] == r["method"] and q["kernel"] == r["kernel"]
               and not q["replicate"]]
        ref = min(fam, key=lambda q: q["factor"])
        print(f"| {r['name']} (ref {ref['name']}) | " + " | ".join(
            f"{100 * (r[k] - ref[k]) / abs(ref[k]):+.1f} %" for k, _ in keys) + " |")


if __name__ == "__main__":
    main()
