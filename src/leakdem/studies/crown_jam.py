"""Does the crown opening jam? The probability, over independent beds, that the leakage
case's opening arrests the erosion at its start, per particle scale, material, opening
and water table.

    NUMBA_NUM_THREADS=1 python -m leakdem.studies.crown_jam \
        [--scales 3] [--materials table2 calibrated] [--widths 0.13 0.15 0.17] \
        [--gwls 0 4] [--seeds 1 2 3 4 5] [--window 0.5] [--pipe same ...] [--wall 0 ...] \
        [--locked-in 1 ...] [--calibration results/jam/calibration.h5] [--out results/jam]

Scene: the default profile (config/config.yaml: the paper's 8 m x 4 m box and 1 m pipe),
with the particle scale given and the opening scaled with the particles as the default
profile does (W/d = 8.7, 10, 11.3 for the paper's 13, 15, 17 cm at any scale). Each run
starts from an equilibrated bed (the project's own bed generation with ``bed.seed``; beds
are cached per scale, material and seed under ``<out>/beds/`` and built once) and runs
the leakage case (the project's case runner, seepage coupled when the water table is
above the crown) for ``--window`` seconds of simulated time; no time scaling.

Materials (contact friction mu, rolling resistance mu_r; everything else Table 2):

- ``table2``: mu = mu_r = 0.3, the paper's Table 2 as published;
- ``calibrated``: the friction and rolling resistance of the direct-shear calibration
  artefact (``leakdem shear --calibrate``) given by ``--calibration``.

Pipe contacts (``--pipe``): ``same`` (the disk-disk coefficients, the default of the
engine), or ``mu=<a>,mu_r=<b>`` to give the pipe wall (ball-facet contacts) its own
coefficients, set on the bed's walls before the case starts.

Opening edges (``--wall``): the pipe wall's thickness t at the opening (m;
``geometry.pipe_wall_thickness``): 0 is the zero-thickness arc with sharp corners, t > 0
radial faces of depth t with the grain removed at the bore.

Locked-in stress (``--locked-in f``): before the opening, every radius is multiplied by f
and the bed re-equilibrated under gravity with the material's friction (local damping 0.7,
to the bed's unbalanced-force tolerance), on the same packing. f = 1 leaves the bed as
generated; f slightly below 1 (0.998 removes about the whole mean overlap of 0.17 % of a
radius) releases the stress locked in by the compaction, so the contact forces carry the
weight alone; f above 1 locks more in. ``k0`` in the CSV is the bed's sigma_xx / sigma_zz
(Love-Weber over the far field, |x - x_pipe| >= 1.5 m, 0.8 <= z <= 3.2 m) at the opening.

Several values of ``--pipe``, ``--wall`` and ``--locked-in`` run the choices one at a
time (``one_at_a_time``): the first value of each is the reference, and each other value
is run with the other two at their references, so every row beside the reference row
reads one choice (the target ``crown_jam_choices``).

Verdict of one run: ``jammed`` when no grain was eroded in the second half of the window
(t > window / 2), else ``flowing``; docs/runs/jam.md gives the measured results (the workflow target crown_jam). Why: a grain over a W/d ~ 10 opening that is not held
falls one diameter in sqrt(2 d / g) ~ 0.1 s (scale 3) and the free discharge of such an
opening is hundreds of grains per second, so half a second without a single grain is an
arch that holds under its own overburden, not a lull in the flow. ``eroded_count`` tells
an arch that formed at once (a handful of grains) from one that formed after a flow.

Writes ``jam.csv`` (one row per run; a run already there is skipped, so a stopped study
continues where it stopped), ``jam_series.csv`` (eroded mass against time per run, keyed
by the run's setting: scale, material, pipe, wall, radii factor, opening, water, seed) and
``jam.md`` (per setting: jammed / beds with the Wilson 95 % interval of the probability).
Every CSV row ends in the ``date``, ``revision`` and ``machine`` of the run that wrote it
(``leakdem.io.run_output_fields``; a file written before these columns existed gets them,
blank on its old rows, when the study continues it); ``jam.md`` opens with
``leakdem.io.run_output_header``: the command, and the revisions of the runs in the table,
of their beds and of the calibration artefact.
"""
from __future__ import annotations

import argparse
import copy
import csv
import itertools
import logging
import math
import os
import shlex
import shutil
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from ..config import RunConfig, load_yaml
from ..io import run_output_fields, run_output_header
from ..scenes.bed import generate_bed, write_bed
from ..scenes.case import CaseRun

TABLE2 = (0.3, 0.3)
COLUMNS = ["scale", "material", "mu", "mu_r", "pipe", "wall_m", "locked_in", "k0", "relax_ratio", "W_paper_m", "W_model_m",
           "W_over_d", "gwl_m", "seed", "window_s", "n_particles", "eroded_count", "eroded_mass_kg_per_m", "t_first_s", "t_last_s",
           "eroded_last_half", "verdict", "wall_s", "bed_wall_s"]
# Sensitivity of the verdict: a run with fewer grains than this in the window's second half
# is a trickle through a nearly closed arch (flowing runs carry tens to hundreds there).
TRICKLE = 5
KEY = ("scale", "material", "pipe", "wall_m", "locked_in", "W_paper_m", "gwl_m", "seed", "window_s")
# Every row of both CSV files ends in these (leakdem.io.run_output_fields).
PROVENANCE = ["date", "revision", "machine"]
SERIES_COLUMNS = ["scale", "material", "pipe", "wall_m", "locked_in", "W_paper_m", "gwl_m", "seed", "t_s",
                  "eroded_mass_kg_per_m"]
# Series columns a file written before them lacks: blank on its old rows (their setting is
# not known; the runs' own rows in jam.csv always had them).
SERIES_ADDED = ["wall_m", "locked_in"]


def wilson(k: int, n: int, z: float = 1.96):
    """Wilson score interval of a binomial proportion k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def calibrated_material(path: Path):
    """(friction, rolling friction, angle reached, converged) of a calibration artefact: the
    workflow's ``calibration.h5`` (group ``chosen``) or ``leakdem shear --calibrate``'s."""
    with h5py.File(path, "r") as f:
        if "chosen" in f:
            c = f["chosen"].attrs
            return (float(c["friction"]), float(c["rolling_friction"]), float(c["phi_deg"]),
                    bool(f.attrs["converged"]))
        g = f["calibration"]
        best = int(g.attrs["best"])
        return (float(g.attrs["friction"]), float(g.attrs["rolling_friction"]),
                float(g["phi_deg"][()][best]), bool(g.attrs["converged"]))


def parse_pipe(text: str):
    """``same`` -> None; ``mu=0,mu_r=0`` -> (0.0, 0.0). Anything else raises a
    ``ValueError`` that quotes the text and says the form expected."""
    if text == "same":
        return None
    form = f"--pipe {text!r}: expected 'same' or 'mu=<a>,mu_r=<b>' (two numbers >= 0)"
    vals = {}
    for kv in text.split(","):
        name, sep, value = kv.partition("=")
        name = name.strip()
        if not sep or name not in ("mu", "mu_r") or name in vals:
            raise ValueError(form)
        try:
            vals[name] = float(value)
        except ValueError:
            raise ValueError(form) from None
        if not vals[name] >= 0.0 or math.isinf(vals[name]):
            raise ValueError(form)
    if set(vals) != {"mu", "mu_r"}:
        raise ValueError(form)
    return vals["mu"], vals["mu_r"]


def base_config(profile: Path, scale: float, mu: float, mu_r: float, seed: int, window: float) -> dict:
    cfg = load_yaml(profile)
    for k in ("profile", "description", "convergence", "shear", "sweep", "overwrite"):
        cfg.pop(k, None)
    cfg = copy.deepcopy(cfg)
    cfg.setdefault("particles", {})["particle_scale"] = float(scale)
    cfg["contact"] = {**cfg.get("contact", {}), "friction": float(mu), "rolling_friction": float(mu_r)}
    cfg.setdefault("bed", {})["seed"] = int(seed)
    lk = cfg.setdefault("leakage", {})
    lk.update({"duration": float(window), "output_interval": window / 20.0, "time_scaling": "none",
               "checkpoint_interval": 1e3 * window,  # no checkpoints: a run is short
               "scale_opening_with_particles": True, "replicates": 1})
    return cfg


def bed_path(out: Path, scale, material, seed) -> Path:
    return out / "beds" / f"bed_s{scale:g}_{material}_seed{seed}.h5"


def ensure_bed(path: Path, cfg: dict) -> float:
    """Build the bed once; returns the wall seconds it took (0 when cached)."""
    if path.exists():
        return 0.0
    path.parent.mkdir(parents=True, exist_ok=True)
    scene = RunConfig.from_dict(cfg).scene
    t0 = time.perf_counter()
    sim, report = generate_bed(scene)
    write_bed(path, sim, scene, report, raw_config=cfg)
    wall = time.perf_counter() - t0
    print(f"  bed {path.name}: {int(sim.p.alive.sum())} particles, porosity {report['porosity']:.4f}, "
          f"{wall:.0f} s", flush=True)
    return wall


def far_field_k0(sim, run) -> float:
    """sigma_xx / sigma_zz (Love-Weber) of the contacts with their point in the far field."""
    g = run.scene.geometry
    c = sim.contacts()
    sel = (np.abs(c.cx - g.pipe_x) >= 1.5) & (c.cz >= 0.8) & (c.cz <= 3.2)
    # Force on j from i along the branch i -> j: positive products are compression.
    sxx = float(np.sum(c.fx[sel] * c.lx[sel]))
    szz = float(np.sum(c.fz[sel] * c.lz[sel]))
    return sxx / szz if szz > 0 else math.nan


def lock_in(sim, factor: float, tol: float, max_steps: int = 100_000) -> float:
    """Multiply every radius by ``factor`` and re-equilibrate under gravity (local damping
    0.7) to the bed's tolerance or ``max_steps``; returns the unbalanced-force ratio reached
    (some shrunk packings keep a few disks rattling in a cage, so the mean ratio stalls near
    1e-2 although the packing has settled; the CSV records it)."""
    from ..scenes.bed import _relax
    sim.scale_radii(factor)
    sim.set_timestep(None)
    sim.set_local_damping(0.7)
    ratio = _relax(sim, tol, max_steps, 1000, "locked-in stress")
    sim.p.x0[:] = sim.p.x
    sim.p.z0[:] = sim.p.z
    return float(ratio)


def one_at_a_time(pipes: list[str], walls: list[float], locked_ins: list[float]) -> list[tuple]:
    """The settings of the modelling choices to run: the first value of each option is the
    reference, and each other value is run with the other two choices at their references
    (one choice changed at a time, so each row beside the reference reads one choice)."""
    ref = (pipes[0], walls[0], locked_ins[0])
    out = [ref]
    for i, values in enumerate((pipes, walls, locked_ins)):
        for v in values[1:]:
            setting = ref[:i] + (v,) + ref[i + 1:]
            if setting not in out:
                out.append(setting)
    return out


def one_run(cfg: dict, W: float, gwl: float, bed: Path, pipe, work: Path, mesh_root: Path,
            wall: float = 0.0, locked_in: float = 1.0) -> dict:
    cfg = {**cfg, "cases": {"jam": {"defect_width": float(W), "gwl": float(gwl)}},
           "geometry": {**cfg.get("geometry", {}), "pipe_wall_thickness": float(wall)}}
    run = RunConfig.from_dict(cfg)
    scale = run.scene.particles.particle_scale
    out = work / "case.h5"
    # The seepage mesh depends on the opening and the scale only: cached across seeds.
    wd = mesh_root / f"s{scale:g}_W{W:g}_gwl{gwl:g}"
    t0 = time.perf_counter()
    cr = CaseRun(run, "jam", bed, out, work_dir=wd, progress=False)
    m = cr.sim0.model
    assert math.isclose(m.friction, run.scene.contact.friction) and \
        math.isclose(m.rolling_friction, run.scene.contact.rolling_friction), "bed material differs"
    if pipe is not None:
        iw = cr.sim0.walls.index("pipe")
        cr.sim0.walls.mu[iw], cr.sim0.walls.mu_r[iw] = pipe
        cr.sim0.set_model(cr.sim0.model)  # re-resolve the walls' coefficients
    relax_ratio = math.nan
    if locked_in != 1.0:
        relax_ratio = lock_in(cr.sim0, locked_in, run.scene.bed.ratio_tolerance)
    k0 = far_field_k0(cr.sim0, run)
    summary = cr.execute()
    wall = time.perf_counter() - t0
    with h5py.File(out) as f:
        kind = f["removed/kind"][()]
        t_rm = f["removed/t"][()][kind == 1]
        m_rm = f["removed/mass"][()][kind == 1]
        series_t = f["series/t"][()]
        series_m = f["series/removed_mass"][()]
    T = summary["duration"]
    late = int(np.sum(t_rm > 0.5 * T))
    d = run.scene.particles.mean_diameter
    return {"W_model_m": cr.width, "W_over_d": cr.width / d, "k0": k0, "relax_ratio": relax_ratio, "n_particles": summary["n_particles_initial"],
            "eroded_count": int(t_rm.size), "eroded_mass_kg_per_m": float(m_rm.sum()),
            "t_first_s": float(t_rm.min()) if t_rm.size else math.nan,
            "t_last_s": float(t_rm.max()) if t_rm.size else math.nan,
            "eroded_last_half": late, "verdict": "flowing" if late else "jammed",
            "wall_s": wall, "series": (series_t, series_m)}


def fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return v


def key_of(row) -> tuple:
    out = []
    for k in KEY:
        v = row[k]
        out.append(round(float(v), 6) if k in ("scale", "W_paper_m", "gwl_m", "window_s", "wall_m", "locked_in") else
                   (int(v) if k == "seed" else str(v)))
    return tuple(out)


def read_rows(path: Path) -> list[dict]:
    """The rows of a CSV file as dicts of text (by the header's names, so columns the
    reader does not use, such as ``date``, ``revision``, ``machine``, are carried along)."""
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def open_append(path: Path, columns: list[str], added: list[str] = PROVENANCE):
    """Open a CSV file to append rows of ``columns``: a new or empty file gets the header;
    a file whose header is ``columns`` without some of the ``added`` columns (the
    provenance, by default: written before they existed) is rewritten once with the full
    header, its rows blank there. A header lacking any other column is refused (a file of
    another study). Returns the open file, to close by the caller."""
    if path.exists() and path.stat().st_size > 0:
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, [])
            old = list(reader)
        if header != columns:
            missing = [c for c in columns if c not in header]
            if any(c not in added for c in missing):
                raise ValueError(f"{path} has the columns of another study (it lacks {', '.join(missing)}): "
                                 "move it away or give another --out")
            tmp = path.with_name(f".{path.name}.tmp")
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(columns)
                for line in old:
                    rec = dict(zip(header, line))
                    w.writerow([rec.get(c, "") for c in columns])
            os.replace(tmp, path)
        return open(path, "a", newline="")
    fh = open(path, "w", newline="")
    csv.writer(fh).writerow(columns)
    fh.flush()
    return fh


def artefact_revisions(rows: list[dict], out: Path, calibration: Path | None) -> list[str]:
    """The git revisions the table's results were computed at: each row's run, the bed it
    ran on (where still under ``<out>/beds/``) and the calibration artefact, if read."""
    revs = {r.get("revision") or "" for r in rows}
    paths = {bed_path(out, float(r["scale"]), r["material"], int(r["seed"])) for r in rows}
    if calibration is not None:
        paths.add(calibration)
    for p in sorted(paths):
        if p.exists():
            try:
                with h5py.File(p, "r") as f:
                    v = f.attrs.get("git_revision", "")
            except OSError:
                continue
            revs.add(v.decode() if isinstance(v, bytes) else str(v))
    return sorted(r for r in revs if r and r != "unknown")


def write_md(rows: list[dict], path: Path, note: str, command: str = "python -m leakdem.studies.crown_jam",
             computed_at=()):
    groups = {}
    for r in rows:
        k = (float(r["scale"]), r["material"], r["pipe"], float(r["W_paper_m"]), float(r["gwl_m"]),
             float(r["window_s"]), float(r["wall_m"]), float(r["locked_in"]))
        groups.setdefault(k, []).append(r)
    lines = ["# Crown-opening jam probability", "", *run_output_header(command, computed_at), note, "",
             "| scale | material | pipe contacts | pipe wall (m) | radii x (K0) | W paper (cm) | W/d | water | "
             f"window (s) | jammed / beds | P(jam) | Wilson 95 % | seeds jammed | < {TRICKLE} grains in 2nd half | "
             "eroded kg/m (flowing runs, min-max) | wall s / run |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k in sorted(groups):
        rs = sorted(groups[k], key=lambda r: int(r["seed"]))
        n = len(rs)
        jam = [r for r in rs if r["verdict"] == "jammed"]
        lo, hi = wilson(len(jam), n)
        flow = [float(r["eroded_mass_kg_per_m"]) for r in rs if r["verdict"] != "jammed"]
        mass = f"{min(flow):.0f}-{max(flow):.0f}" if flow else "-"
        seeds = ",".join(r["seed"] for r in jam) or "-"
        wall = np.mean([float(r["wall_s"]) for r in rs])
        slow = [r for r in rs if int(r["eroded_last_half"]) < TRICKLE]
        lo2, hi2 = wilson(len(slow), n)
        water = "dry" if k[4] == 0 else f"GWL {k[4]:g} m"
        k0 = np.mean([float(r["k0"]) for r in rs])
        lines.append(f"| {k[0]:g} | {k[1]} | {k[2]} | {k[6]:g} | {k[7]:g} ({k0:.2f}) | {100 * k[3]:g} | "
                     f"{float(rs[0]['W_over_d']):.1f} | {water} | "
                     f"{k[5]:g} | {len(jam)}/{n} | {len(jam) / n:.2f} | {lo:.2f}-{hi:.2f} | {seeds} | "
                     f"{len(slow)}/{n} ({lo2:.2f}-{hi2:.2f}) | {mass} | "
                     f"{wall:.0f} |")
    lines += ["", *per_bed_lines(rows)]
    path.write_text("\n".join(lines) + "\n")


def per_bed_lines(rows: list[dict]) -> list[str]:
    """Per scale and material, the beds that jammed at any of their settings. The settings
    run on one bed are the same packing, not independent draws (a packing that holds an
    arch on the crown jams at every opening), so the rows do not pool into a tighter
    interval: the independent draws are the beds."""
    beds = {}
    for r in rows:
        beds.setdefault((float(r["scale"]), r["material"]), {}).setdefault(r["seed"], []).append(r["verdict"] == "jammed")
    out = ["Per bed (the independent draws: the settings on one bed share its packing, so the rows above do not "
           "pool into a tighter interval):", ""]
    for (scale, material), by_seed in sorted(beds.items()):
        any_jam = sorted((s for s, v in by_seed.items() if any(v)), key=int)
        lo, hi = wilson(len(any_jam), len(by_seed))
        out.append(f"- scale {scale:g}, {material}: {len(any_jam)} of {len(by_seed)} beds jammed at one setting or more "
                   f"(Wilson 95 % {lo:.2f}-{hi:.2f}; seeds {', '.join(any_jam) or '-'}); "
                   f"{sum(map(sum, by_seed.values()))} of {sum(map(len, by_seed.values()))} runs jammed")
    return out


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m leakdem.studies.crown_jam", description=__doc__.splitlines()[0])
    ap.add_argument("--profile", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--scales", type=float, nargs="+", default=[3.0])
    ap.add_argument("--materials", nargs="+", default=["table2", "calibrated"], choices=["table2", "calibrated"])
    ap.add_argument("--widths", type=float, nargs="+", default=[0.13, 0.15, 0.17], help="openings at the paper's scale (m)")
    ap.add_argument("--gwls", type=float, nargs="+", default=[0.0, 4.0], help="water tables (m; 0 = dry)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--window", type=float, default=0.5, help="simulated seconds per run")
    ap.add_argument("--pipe", nargs="+", default=["same"],
                    help="'same' or 'mu=<a>,mu_r=<b>' for the disk-pipe contacts (several: see one_at_a_time)")
    ap.add_argument("--wall", type=float, nargs="+", default=[0.0],
                    help="pipe wall thickness at the opening (m; 0 = sharp arc)")
    ap.add_argument("--locked-in", type=float, nargs="+", default=[1.0],
                    help="radius factor applied and re-equilibrated before the opening")
    ap.add_argument("--calibration", type=Path, default=Path("results/jam/calibration.h5"))
    ap.add_argument("--out", type=Path, default=Path("results/jam"))
    ap.add_argument("--stop-at", default=None, help="local time HH:MM after which no new run starts")
    return ap


def main(argv=None) -> int:
    ap = parser()
    args = sys.argv[1:] if argv is None else list(argv)
    a = ap.parse_args(args)
    try:
        pipes = {text: parse_pipe(text) for text in a.pipe}
    except ValueError as exc:
        ap.error(str(exc))
    settings = one_at_a_time(a.pipe, a.wall, a.locked_in)
    command = " ".join(["python -m leakdem.studies.crown_jam", shlex.join(args)]).strip()
    logging.getLogger("leakdem.scenes.case").setLevel(logging.ERROR)
    a.out.mkdir(parents=True, exist_ok=True)
    mats = {"table2": TABLE2}
    note = ("Verdict: `jammed` = no grain eroded in the second half of the window; the column "
            f"'< {TRICKLE} grains' counts the runs that jammed or only trickled there. "
            "Table 2: mu = mu_r = 0.3.")
    calibration = None
    if "calibrated" in a.materials or a.calibration.exists():
        calibration = a.calibration
        mu, mu_r, phi, conv = calibrated_material(a.calibration)
        mats["calibrated"] = (mu, mu_r)
        note += (f" Calibrated: mu = {mu:.4g}, mu_r = {mu_r:.4g} (direct shear {phi:.2f} deg, "
                 f"{'converged' if conv else 'NOT converged'}; {a.calibration}).")
    csv_path = a.out / "jam.csv"
    series_path = a.out / "jam_series.csv"
    mesh_root = a.out / "work"
    try:
        fh = open_append(csv_path, COLUMNS + PROVENANCE)
        sfh = open_append(series_path, SERIES_COLUMNS + PROVENANCE, PROVENANCE + SERIES_ADDED)
    except ValueError as exc:
        ap.error(str(exc))
    rows = read_rows(csv_path)
    done = {key_of(r) for r in rows}
    w = csv.DictWriter(fh, fieldnames=COLUMNS + PROVENANCE)
    sw = csv.writer(sfh)
    fields = run_output_fields()
    prov = [fields[k] for k in PROVENANCE]

    def finish():
        fh.close()
        sfh.close()
        done_rows = read_rows(csv_path)
        write_md(done_rows, a.out / "jam.md", note, command, artefact_revisions(done_rows, a.out, calibration))
    stop = None
    if a.stop_at:
        hh, mm = (int(v) for v in a.stop_at.split(":"))
        stop = (hh, mm)
    # Seeds outermost: a study stopped early has (nearly) the same number of beds per setting.
    for seed in a.seeds:
        for scale in a.scales:
            for mat in a.materials:
                mu, mu_r = mats[mat]
                cfg = base_config(a.profile, scale, mu, mu_r, seed, a.window)
                bed = bed_path(a.out, scale, mat, seed)
                bed_wall = None
                for (pipe_text, wall, locked_in), W, gwl in itertools.product(settings, a.widths, a.gwls):
                    row = {"scale": scale, "material": mat, "mu": mu, "mu_r": mu_r, "pipe": pipe_text,
                           "wall_m": wall, "locked_in": locked_in,
                           "W_paper_m": W, "gwl_m": gwl, "seed": seed, "window_s": a.window}
                    if key_of(row) in done:
                        continue
                    if stop is not None and time.localtime()[3:5] >= stop:
                        print(f"stop time {a.stop_at} reached: not starting more runs", flush=True)
                        finish()
                        return 0
                    if bed_wall is None:
                        bed_wall = ensure_bed(bed, cfg)
                    with tempfile.TemporaryDirectory() as tmp:
                        r = one_run(cfg, W, gwl, bed, pipes[pipe_text], Path(tmp), mesh_root, wall, locked_in)
                    st, sm = r.pop("series")
                    row.update(r)
                    row["bed_wall_s"] = bed_wall
                    bed_wall = 0.0
                    w.writerow({**{k: fmt(row[k]) for k in COLUMNS}, **fields})
                    fh.flush()
                    for t_, m_ in zip(st, sm):
                        sw.writerow([scale, mat, pipe_text, fmt(wall), fmt(locked_in), W, gwl, seed, f"{t_:.4g}",
                                     f"{m_:.6g}"] + prov)
                    sfh.flush()
                    done.add(key_of(row))
                    print(f"s{scale:g} {mat:10s} pipe {pipe_text} wall {wall:g} radii x{locked_in:g} "
                          f"(K0 {r['k0']:.3f}) W {W:.2f} ({r['W_over_d']:.1f} d) gwl {gwl:g} "
                          f"seed {seed}: {r['eroded_count']:5d} grains ({r['eroded_mass_kg_per_m']:7.1f} kg/m), "
                          f"last {r['t_last_s']:.3f} s, {r['eroded_last_half']} in 2nd half -> {r['verdict']} "
                          f"({r['wall_s']:.0f} s)", flush=True)
    finish()
    print((a.out / "jam.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
