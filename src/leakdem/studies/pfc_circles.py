"""The shoulders read the paper's way: PFC measurement circles on a 0.5 m grid.

PFC2D's ``measure`` circle averages the stress of the balls whose centres lie in it,
``sigma = (1 - n) / sum V_b * sum_b V_b sigma_b`` with the porosity n of the circle's whole
area, so a circle that overlaps the pipe keeps its full area and reads low, as PFC's does.
Two forms are read: *per ball* (the area-weighted mean of the grains' own Love-Weber
stress, ``sum V_b sigma_b / sum V_b``: the stress inside the grains) and *total* (PFC's,
``sum V_b sigma_b / V_circle``: the stress of the packing, pipe and pores included).

Per packing of the baseline and per reading (1/3, 2/3 of the calibrated horizon and the
horizon, each at its nearest snapshot), the higher shoulder is the largest circle each side
of the defect's vertical, at least one grid step from it, from the crown up to one radius
below the surface; its value and height beside the claims' own reading (C5/C5z: circles of
0.2 D on the fine stress map, averaged over 1 s).

    leakdem pfc-circles --folder results/default --out results/default/pfc_circles.md
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..report.claims.stress import _c5_readings, paper_c5_heights
from .model_reading import READINGS, Variant

__all__ = ["circle_grid_stress", "pfc_shoulders", "write_pfc_circles", "add_pfc_circles_parser"]

GRID = 0.5                 # m, the spacing of the paper's measurement circles (its maps' grid)
RADII = (0.25, 0.5)        # m


def circle_grid_stress(x, z, r, szz, centres_x, centres_z, radius):
    """``(per_ball, total)`` (Pa, arrays [z, x]) of PFC-style circles at every grid centre:
    balls whose centre lies in the circle; per ball = sum A_b s_b / sum A_b, total = sum A_b s_b /
    (pi radius^2). NaN where a circle holds no ball."""
    a = np.pi * np.asarray(r, float) ** 2
    w = a * np.asarray(szz, float)
    per = np.full((centres_z.size, centres_x.size), np.nan)
    tot = np.full_like(per, np.nan)
    area = math.pi * radius ** 2
    for iz, zc in enumerate(centres_z):
        band = np.abs(z - zc) <= radius
        xb, zb, ab, wb = x[band], z[band], a[band], w[band]
        for ix, xc in enumerate(centres_x):
            inside = (xb - xc) ** 2 + (zb - zc) ** 2 <= radius ** 2
            if inside.any():
                per[iz, ix] = wb[inside].sum() / ab[inside].sum()
                tot[iz, ix] = wb[inside].sum() / area
    return per, tot


def pfc_shoulders(run, t: float, g: dict, radius: float, grid: float = GRID) -> dict:
    """The higher shoulder of PFC circles at the snapshot nearest ``t``: ``{'per_ball':
    (Pa, x, z), 'total': (Pa, x, z), 't_snapshot': s}``."""
    snaps = run.snapshots()
    k = int(np.argmin([abs(float(s["t"]) - t) for s in snaps]))
    d = run.snapshot(snaps[k]["name"], "x", "z", "r", "particle_szz")
    W, H = float(g["width"]), float(g["height"])
    xa = float(g["pipe_x"])
    crown = float(g["pipe_z"]) + 0.5 * float(g["pipe_diameter"])
    cx = np.arange(grid, W - grid / 2, grid)
    cz = np.arange(grid, H - grid / 2, grid)
    per, tot = circle_grid_stress(d["x"], d["z"], d["r"], d["particle_szz"], cx, cz, radius)
    X, Z = np.meshgrid(cx, cz)
    window = (np.abs(X - xa) >= grid - 1e-9) & (Z >= crown - 1e-9) & (Z <= H - radius + 1e-9)
    out = {"t_snapshot": float(snaps[k]["t"])}
    for name, m in (("per_ball", per), ("total", tot)):
        f = np.where(window & np.isfinite(m), m, -np.inf)
        if not np.isfinite(f).any():
            out[name] = (math.nan, math.nan, math.nan)
            continue
        iz, ix = np.unravel_index(int(np.argmax(f)), f.shape)
        out[name] = (float(m[iz, ix]), float(cx[ix]), float(cz[iz]))
    return out


def write_pfc_circles(v: Variant, out: Path, command: str) -> Path:
    from ..io import git_revision, host_cpu
    g = v.geometry
    D = float(g["pipe_diameter"])
    crown = float(g["pipe_z"]) + 0.5 * D
    runs = [r for r in v.ev.packings(v.baseline) if r is not None]
    zp = paper_c5_heights(g)
    lines = ["# The shoulders read the paper's way: PFC measurement circles", "",
             f"- date: {datetime.date.today().isoformat()}", f"- revision: {git_revision()[:7]}",
             f"- machine: {os.cpu_count()} cores, {host_cpu()['cpu']}", f"- command: `{command}`", "",
             f"{v.label}: case 2 on {len(runs)} flowing packings, crown at z = {crown:.2f} m, calibrated horizon "
             f"{v.horizon.t:.3g} s. Circles on a {GRID:g} m grid, balls whose centres lie inside; circles over the pipe "
             f"keep their whole area, as PFC's do. The paper: 77 -> 69 kPa at z {zp[0]:.2f} -> {zp[1]:.2f} m.", "",
             "| reading | ours (C5: 0.2 D circles, fine map, 1 s mean): kPa at z (m) | "
             + " | ".join(f"PFC r = {R:g} m, {form}: kPa at z (m)" for R in RADII for form in ("per ball", "total"))
             + " |", "|---|---|" + "---|" * (2 * len(RADII))]
    summary = {}
    for frac, lab in READINGS:
        t = frac * v.horizon.t
        ours = [_c5_readings(r, v.horizon.t, g)["vals"][lab] for r in runs]
        cells = [f"{np.mean([o[0] for o in ours]) / 1e3:.1f} at {np.mean([o[1] for o in ours]):.2f}"]
        ts = []
        for R in RADII:
            reads = [pfc_shoulders(r, t, g, R) for r in runs]
            ts += [x["t_snapshot"] for x in reads]
            for form in ("per_ball", "total"):
                p = np.array([x[form][0] for x in reads])
                z = np.array([x[form][2] for x in reads])
                summary[(lab, R, form)] = (float(np.nanmean(p)), float(np.nanmean(z)))
                cells.append(f"{np.nanmean(p) / 1e3:.1f} at {np.nanmean(z):.2f} (z {np.nanmin(z):.1f}-{np.nanmax(z):.1f})")
        lines.append(f"| {lab} (t = {t:.3g} s; snapshots {min(ts):.3g}-{max(ts):.3g} s) | " + " | ".join(cells) + " |")
    lines += ["", "Means over the packings; the PFC heights are grid points, their range over the packings in "
              "brackets. The per-ball form is the grains' own stress (about 1 / (1 - n) above the packing's); the "
              "total form is PFC's.", ""]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    return out


def cmd_pfc_circles(args) -> int:
    folder = Path(args.folder)
    if not (folder / "cases").is_dir():
        raise ConfigError("--folder", str(folder), "a results folder with case artefacts in cases/")
    v = Variant(args.label or folder.name, folder)
    cmd = f"leakdem pfc-circles --folder {folder} --out {args.out}"
    print(write_pfc_circles(v, args.out, cmd))
    return 0


def add_pfc_circles_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("pfc-circles", help="the baseline's shoulders on PFC-style measurement circles",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--folder", type=Path, required=True, help="a profile's results folder (results/default)")
    p.add_argument("--label", help="its name in the table (default: the folder's name)")
    p.add_argument("--out", type=Path, default=Path("results/default/pfc_circles.md"), help="the Markdown table")
    p.set_defaults(func=cmd_pfc_circles)
    return p
