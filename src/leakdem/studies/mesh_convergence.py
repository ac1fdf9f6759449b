"""Mesh convergence of the seepage coupling at a fixed kernel width (issue 12).

Builds variants of the convergence study's baseline (case 2 of a profile, by default at
particle_scale 5 so one run costs a minute or two of one core): porosity method
``centre`` or ``kernel`` (at one or more kernel widths) times mesh factors, all on one bed,
runs them one at a time with ``leakdem bed`` / ``leakdem case`` and tabulates eroded mass,
max settlement, pit width and the inflow at the end of each run.

Usage (from the repository's root: ``--profile`` and the schema it is validated with,
``workflow/schemas/config.schema.yaml``, are read relative to it)::

    python -m leakdem.studies.mesh_convergence --out-dir /tmp/meshconv [--particle-scale 5]
        [--mesh-factors 1 0.5 0.25] [--kernels 2 4 6] [--centre] [--replicates 1 2]
        [--table-only]

Reads the profile (``config/config.yaml`` by default; no results folder: the study makes
its own bed). Writes under ``--out-dir``: ``configs/`` (``bed.yaml`` and one config per
run), ``logs/``, ``bed.h5``, one ``<run>.h5`` per run, ``mesh_convergence.md`` (the tables) and ``table.json`` (every row);
prints the tables (Markdown). Runs whose artefact exists are not repeated;
``--table-only`` only tabulates.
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

from ..docs import SCHEMA
from .convergence import ConvergenceConfig, plan_variants, read_run

# Deviation of each run from the finest mesh of its method and kernel, and the noise floor
# (range over mean) of the realisations at mesh factor 1.
KEYS = [("removed_mass", "eroded mass"), ("max_settlement", "settlement"),
        ("pit_width", "pit width"), ("inflow0", "inflow at start"), ("inflow", "inflow at end")]


def validated(cfg: dict, schema_path=SCHEMA) -> dict:
    """``cfg`` checked against the workflow's schema with every default filled in, in place
    (as the workflow's ``snakemake.utils.validate`` does when the Snakefile loads)."""
    from jsonschema import Draft202012Validator, validators
    schema = yaml.safe_load(Path(schema_path).read_text())
    properties = Draft202012Validator.VALIDATORS["properties"]

    def set_defaults(validator, props, instance, sch):
        if isinstance(instance, dict):
            for name, sub in props.items():
                if "default" in sub:
                    instance.setdefault(name, copy.deepcopy(sub["default"]))
        yield from properties(validator, props, instance, sch)

    validators.extend(Draft202012Validator, {"properties": set_defaults})(schema).validate(cfg)
    return cfg


def base_config(profile: Path, particle_scale: float) -> tuple[dict, str]:
    cfg = yaml.safe_load(Path(profile).read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    validated(cfg)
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


def plan_runs(mesh_factors, kernels, centre=False, replicates=()) -> list[tuple]:
    """``[(name, method, kernel, mesh factor, replicate)]``: the centre method (with
    ``centre``) and each kernel width at every mesh factor, then the replicates of the
    first kernel (the centre method without kernels) at mesh factor 1."""
    plan = []
    if centre:
        plan += [(f"centre-m{f:g}", "centre", None, f, 0) for f in mesh_factors]
    for k in kernels:
        plan += [(f"kernel{k:g}-m{f:g}", "kernel", k, f, 0) for f in mesh_factors]
    for rep in replicates:
        k = kernels[0] if kernels else None
        m = "kernel" if kernels else "centre"
        plan.append((f"{m}{'' if k is None else format(k, 'g')}-m1-rep{rep}", m, k, 1.0, rep))
    return plan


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


def table_lines(rows, case, particle_scale, header=()) -> list[str]:
    """The printed tables: every run at the end of its run, the noise floor of the
    realisations at mesh factor 1 (where there are two or more) and each run's deviation
    from the finest mesh of its method and kernel; ``header`` (the run output's lines)
    follows the title."""
    L = ["", f"# case {case}, particle_scale {particle_scale:g}; end of run", *header,
         "| run | method | kernel (d) | mesh factor | eroded mass (kg/m) | max settlement (m) "
         "| pit width (m) | inflow at start (m^2/s) | inflow at end (m^2/s) | wall (s) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['name']} | {r['method']} | {'' if r['kernel'] is None else format(r['kernel'], 'g')} "
                 f"| {r['factor']:g} | {r['removed_mass']:.1f} | {r['max_settlement']:.3f} "
                 f"| {r['pit_width']:.2f} | {r['inflow0']:.2f} | {r['inflow']:.3g} | {r['wall_seconds']:.0f} |")
    reps = [r for r in rows if r["factor"] == 1.0 and (r["replicate"] or f"{r['name']}-rep1"
                                                      in {q["name"] for q in rows})]
    if len(reps) >= 2:
        L += ["", f"noise floor ({len(reps)} realisations of {reps[0]['name']}): " + ", ".join(
            f"{lab} {100 * (max(q[k] for q in reps) - min(q[k] for q in reps)) / abs(np.mean([q[k] for q in reps])):.1f} %"
            for k, lab in KEYS)]
    L += ["", "| run | " + " | ".join(f"{lab} dev" for _, lab in KEYS) + " |", "|---|" + "---|" * len(KEYS)]
    for r in rows:
        if r["replicate"]:
            continue
        fam = [q for q in rows if q["method"] == r["method"] and q["kernel"] == r["kernel"]
               and not q["replicate"]]
        ref = min(fam, key=lambda q: q["factor"])
        L.append(f"| {r['name']} (ref {ref['name']}) | " + " | ".join(
            f"{100 * (r[k] - ref[k]) / abs(ref[k]):+.1f} %" for k, _ in KEYS) + " |")
    return L


def command_line(a) -> str:
    """The command that makes these tables, every option spelled out."""
    words = ["python -m leakdem.studies.mesh_convergence", "--profile", str(a.profile), "--out-dir", str(a.out_dir),
             "--particle-scale", format(a.particle_scale, "g"),
             "--mesh-factors", *(format(f, "g") for f in a.mesh_factors), "--kernels", *(format(k, "g") for k in a.kernels)]
    if a.centre:
        words.append("--centre")
    if a.replicates:
        words += ["--replicates", *map(str, a.replicates)]
    if a.table_only:
        words.append("--table-only")
    return " ".join(words)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="config/config.yaml")
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--particle-scale", type=float, default=5.0)
    ap.add_argument("--mesh-factors", type=float, nargs="+", default=[1.0, 0.5, 0.25])
    ap.add_argument("--kernels", type=float, nargs="*", default=[4.0])
    ap.add_argument("--centre", action="store_true", help="also run the centre method")
    ap.add_argument("--replicates", type=int, nargs="*", default=[],
                    help="replicate indices (> 0) of the first kernel at mesh factor 1")
    ap.add_argument("--table-only", action="store_true")
    ap.add_argument("--calibration", default=None,
                    help="the profile's calibration artefact, given to the bed and every case where the profile's "
                         "contact.source is calibrated (the default profile's)")
    a = ap.parse_args(argv)
    out = Path(a.out_dir)
    (out / "configs").mkdir(parents=True, exist_ok=True)
    (out / "logs").mkdir(exist_ok=True)
    base, case = base_config(Path(a.profile), a.particle_scale)
    leakdem = [sys.executable, "-m", "leakdem.cli"]
    plan = plan_runs(a.mesh_factors, a.kernels, a.centre, a.replicates)

    bed = out / "bed.h5"
    bed_cfg = out / "configs" / "bed.yaml"
    bed_cfg.write_text(yaml.safe_dump(json.loads(json.dumps(base)), sort_keys=False))
    if not bed.exists() and not a.table_only:
        cal = ["--calibration", str(a.calibration)] if a.calibration else []
        w = run(leakdem + ["bed", "--config", str(bed_cfg), *cal, "--out", str(bed)],
                out / "logs" / "bed.log")
        print(f"bed: {w:.0f} s", flush=True)
    rows, revisions = [], []
    for name, method, kernel, factor, rep in plan:
        path = out / f"{name}.h5"
        cfgp = out / "configs" / f"{name}.yaml"
        cfgp.write_text(yaml.safe_dump(json.loads(json.dumps(variant(base, method, kernel, factor))),
                                       sort_keys=False))
        if not path.exists() and not a.table_only:
            cmd = leakdem + ["case", "--config", str(cfgp), "--bed", str(bed), "--case", case,
                             *(["--calibration", str(a.calibration)] if a.calibration else []), "--threads", "1", "--work-dir", str(out / "work" / name),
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
            with h5py.File(path, "r") as f:
                revisions.append(str(f.attrs.get("git_revision", "")))
    if not rows:
        return 0
    from ..io import run_output_header
    header = run_output_header(command_line(a), revisions)
    text = "\n".join(table_lines(rows, case, a.particle_scale, header))
    print(text)
    (out / "mesh_convergence.md").write_text(text + "\n")
    (out / "table.json").write_text(json.dumps(rows, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
