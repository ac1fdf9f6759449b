"""How high the shoulder stress sits above the crown, read three ways (claim C5's height).

    python -m leakdem.studies.shoulder_height [--out results/default/shoulder_height.md]
        [RUN.h5 ...]

Without runs: the default profile's baseline packings (results/default/cases/W0.15_gwl4_r*.h5)
and the ladder's runs at scale 2.5 and finer with the anchor (results/default/ladder/cases/),
those that exist.

C5 says the baseline's shoulder peak moves down from z 2.5 to 2.0 m, 1.0 and 0.5 pipe
diameters above the crown. The claims read the shoulder as the largest vertical stress of
C5's own circles (``leakdem.report.claims.stress.averaged_circles``: the peak window's
radius, the moving average of the claims) in its window beside the defect, from the crown
up; the vertical stress grows with depth, so such a maximum may sit at the window's floor
whatever the load paths do. This reads, at each height row of circles, the largest value
in the shoulder window and the mean of the far field at the same height (circles 3 pipe
diameters or more from the defect's vertical: 3 m in the paper's box) and gives the height (in pipe diameters above the crown)
of three maxima: of the stress itself (the claims' reading), of its excess over the far
field, and of its ratio to it. Readings: the start, and 1/3, 2/3 and all of each run's
calibrated horizon (a run that reaches no horizon, e.g. a short anchor, at its last
sample). Seconds of CPU.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from ..io import run_output_header
from ..report.claims.stress import SHOULDER_MIN_OFFSET_D, averaged_circles, paper_c5_heights
from ..report.horizon import calibrated_horizon
from ..report.study import Missing, Run

FAR_FIELD_D = 3.0   # circles this many pipe diameters from the defect's vertical or farther: the far field


def profile(run: Run, t: float) -> dict:
    """Rows of (z, shoulder max, far-field mean) at ``t`` and the three maxima's heights (D)."""
    g = run.geometry()
    D = float(g["pipe_diameter"])
    x, z, m, valid, w, _ = averaged_circles(run, t, g)
    X = np.meshgrid(x, z)[0]
    d = np.abs(X - w.x_axis)
    inside = valid & (d <= w.half_width) & (d >= SHOULDER_MIN_OFFSET_D * D)
    far = valid & (d >= FAR_FIELD_D * D)
    rows = []
    for j, zz in enumerate(z):
        if not (w.z_min - 1e-9 <= zz <= w.z_max + 1e-9) or not inside[j].any() or not far[j].any():
            continue
        rows.append((float(zz), float(np.max(m[j][inside[j]])), float(np.mean(m[j][far[j]]))))
    if not rows:
        raise Missing(f"{run.path.name}: no shoulder circles at t = {t:.3g} s")
    r = np.array(rows)
    h = (r[:, 0] - w.z_min) / D
    k_max, k_ex, k_ra = int(np.argmax(r[:, 1])), int(np.argmax(r[:, 1] - r[:, 2])), int(np.argmax(r[:, 1] / r[:, 2]))
    return {"max": (r[k_max, 1], h[k_max]), "excess": (r[k_ex, 1] - r[k_ex, 2], h[k_ex]),
            "ratio": (r[k_ra, 1] / r[k_ra, 2], h[k_ra]), "floor": float(h[0]), "rows": r}


def readings(run: Run) -> list[tuple[str, float]]:
    try:
        th = calibrated_horizon([run]).t
    except Missing:
        th = math.nan
    if math.isfinite(th):
        return [("start", 0.0), ("1/3", th / 3), ("2/3", 2 * th / 3), ("horizon", th)]
    return [("start", 0.0), ("last sample", float(run.series("t")[-1]))]


def default_runs(root: Path = Path("results/default")) -> list[Path]:
    """The baseline's packings, then the ladder's runs at scale 2.5 and finer, then the anchor."""
    ladder = sorted(root.glob("ladder/cases/s*.h5"), key=lambda p: (-float(p.stem[1:].split("-r")[0]), p.stem))
    fine = [p for p in ladder if float(p.stem[1:].split("-r")[0]) <= 2.5]
    return sorted(root.glob("cases/W0.15_gwl4_r*.h5")) + fine + sorted(root.glob("ladder/cases/anchor-*.h5"))


def paper_heights_text(paths) -> str:
    """C5's heights (z 2.5 -> 2.0 m of the paper's box) in D above the crown of the first
    run's own geometry (leakdem.report.claims.stress.paper_c5_heights)."""
    g = Run(paths[0]).geometry()
    D = float(g["pipe_diameter"])
    crown = float(g["pipe_z"]) + 0.5 * D
    z0, z1 = paper_c5_heights(g)
    return f"{(z0 - crown) / D:.2f} D, then {(z1 - crown) / D:.2f} D above this geometry's crown."


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", type=Path, help="case artefacts (.h5); default: see the docstring")
    ap.add_argument("--out", type=Path, default=Path("results/default/shoulder_height.md"))
    a = ap.parse_args(argv)
    if not a.runs:
        a.runs = default_runs()
        if not a.runs:
            ap.error("no runs given and none of the default profile's baseline or ladder runs exist")
    runs = [Run(p) for p in a.runs]
    command = "python -m leakdem.studies.shoulder_height " + " ".join(map(str, a.runs)) + f" --out {a.out}"
    L = ["# How high the shoulder stress sits (claim C5's height)", "",
         *run_output_header(command, [r.attrs.get("git_revision", "") for r in runs]),
         "Measured on the runs below (the method: the docstring of leakdem.studies.shoulder_height). Heights in pipe diameters above the crown, of the shoulder window's largest circle "
         "value (the claims' reading), of its excess over the far field at the same height, and of its ratio "
         f"to it; the far field is every circle {FAR_FIELD_D:g} pipe diameters or more from the defect's vertical. The "
         "window's lowest row is the floor. The paper: " + paper_heights_text(a.runs),
         "", "| run | scale | reading | t (scaled s) | shoulder max | at (D) | excess max | at (D) | ratio max | at (D) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    heights = {"max": [], "excess": [], "ratio": []}
    floor = math.nan
    for path, run in zip(a.runs, runs):
        if run.opening_jammed():
            L.append(f"| {path.stem} | {run.attrs.get('particle_scale', '-')} | jammed: left out | | | | | | | |")
            continue
        for lab, t in readings(run):
            p = profile(run, t)
            floor = p["floor"]
            if lab != "start":
                for k in heights:
                    heights[k].append(p[k][1])
            L.append(f"| {path.stem} | {float(run.attrs.get('particle_scale', math.nan)):g} | {lab} | {t:.2f} | "
                     f"{p['max'][0] / 1e3:.1f} kPa | {p['max'][1]:.2f} | {p['excess'][0] / 1e3:.1f} kPa | "
                     f"{p['excess'][1]:.2f} | {p['ratio'][0]:.2f} | {p['ratio'][1]:.2f} |")
    L.append("")
    for k, label in (("max", "the shoulder max"), ("excess", "the excess over the far field"),
                     ("ratio", "the ratio to the far field")):
        v = heights[k]
        if v:
            L.append(f"- {label}: {min(v):.2f}-{max(v):.2f} D above the crown over {len(v)} readings after the "
                     f"start ({sum(abs(x - floor) < 1e-9 for x in v)} at the floor, {floor:.2f} D); "
                     f"{sum(x >= 0.75 for x in v)} at 0.75 D or higher.")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text("\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
