"""What the default run cost and how noisy its baseline is: docs/runs/default_run.md.

    python -m leakdem.studies.default_run [--results results/default] [--wall-seconds 3600]
    snakemake -j2 default_run          # the same, after the default run

Reads the profile's Snakemake benchmark files (every job's wall and CPU seconds, peak
memory), the baseline's replicates (case 2 on its packings: each one's calibrated
horizon and, at the median horizon, settlement, pit width, eroded mass, the horizon's
peak stress, R_H and R_V; the noise floor is the range over the mean of the flowing
ones) and, where present, the mesh runs of the convergence study (mesh factors 0.5 and
0.25 against the default mesh, read at the same horizon, beside that noise floor). The
wall time of the whole `snakemake -j2` is the caller's measurement (``--wall-seconds``, else
the seconds `make reproduce` wrote to ``<results>/wall_seconds.txt``; the record says which,
or that none was measured). The file states the revision and the machine.
"""
from __future__ import annotations

import argparse
import math
import os
import platform
from pathlib import Path

import numpy as np

from ..io import run_output_header

QUANTITIES = (("max_settlement", "m", "max settlement"), ("pit_width", "m", "pit width"),
              ("removed_mass", "kg/m", "eroded mass"), ("peak", "Pa", "peak stress above the pipe"),
              ("R_H", "1", "R_H"), ("R_V", "1", "R_V"), ("inflow", "m^2/s", "inflow"))


def state(run, t) -> dict:
    from ..report.claims import retention
    from ..report.horizon import smoothed_peak
    ts = run.series("t")
    out = {q: float(np.interp(t, ts, run.series(q))) for q in ("max_settlement", "pit_width", "removed_mass",
                                                                 "inflow")}
    tp, yp = smoothed_peak(run)
    out["peak"] = float(np.interp(t, tp, yp))
    _, out["R_H"], out["R_V"], _ = retention(run, t)
    return out


def machine() -> str:
    from ..io import host_cpu
    return f"{os.cpu_count()} cores, {host_cpu()['cpu']}, {platform.system()} {platform.release()}"


def revision(runs) -> str:
    """The revision that computed the baseline's artefacts (a summary written after a later
    commit names the code that ran), else this checkout's."""
    from ..io import git_revision
    revs = sorted({str(r.attrs.get("git_revision", ""))[:7] for r in runs} - {""})
    return " and ".join(revs) if revs else git_revision()[:7]


def _fmt(v, unit):
    if not math.isfinite(v):
        return "-"
    return {"Pa": f"{v / 1e3:.1f} kPa", "kg/m": f"{v:,.0f} kg/m", "m": f"{v:.3f} m",
            "m^2/s": f"{v:.2f} m^2/s"}.get(unit, f"{v:.3f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results/default"))
    ap.add_argument("--wall-seconds", type=float, default=None,
                    help="measured wall time of the whole snakemake -j2 run (s); default: <results>/wall_seconds.txt "
                         "(make reproduce writes it) where present")
    ap.add_argument("--note", default="", help="how the wall time was measured (machine load, install)")
    ap.add_argument("--out", type=Path, default=Path("results/default/default_run.md"))
    args = ap.parse_args(argv)
    from ..report.horizon import calibrated_horizon
    from ..report.report import read_benchmarks
    from ..report.study import Missing, Run
    R = args.results
    wall, note = args.wall_seconds, args.note
    if wall is None and (R / "wall_seconds.txt").is_file():
        wall = float((R / "wall_seconds.txt").read_text().split()[0])
        note = note or f"make reproduce's snakemake -j2, from {R / 'wall_seconds.txt'}; the install is not counted"
    bench = read_benchmarks(R / "benchmarks")
    reps = sorted((R / "cases").glob("W0.15_gwl4_r*.h5"))
    runs = [Run(p) for p in reps]
    own = {}
    for p, r in zip(reps, runs):
        try:
            own[p.stem] = calibrated_horizon([r]).t
        except Missing:
            own[p.stem] = math.nan
    flowing = [(p, r) for p, r in zip(reps, runs) if not r.opening_jammed() and math.isfinite(own[p.stem])]
    t_h = float(np.median([own[p.stem] for p, _ in flowing])) if flowing else math.nan
    states = {p.stem: state(r, t_h) for p, r in flowing}
    command = f"python -m leakdem.studies.default_run --results {R} --out {args.out}" + (
        f" --wall-seconds {args.wall_seconds:g}" if args.wall_seconds is not None else "") + (
        " --note '...' (the note in brackets below)" if args.note else "")
    L = ["# The default run", "", *run_output_header(command, [r.attrs.get("git_revision", "") for r in runs]),
         f"Measured on {machine()}; the artefacts were computed at revision {revision(runs)}.", "",
         (f"- `snakemake -j2` on the default profile: **{wall / 60:.1f} min wall**" + (f" ({note})" if note else "")
          + "." if wall is not None else "- `snakemake -j2` on the default profile: wall time not measured "
          "(give --wall-seconds, or run make reproduce, which writes wall_seconds.txt)."),
         f"- Jobs: {len(bench)}, {sum(b['s'] for b in bench) / 60:.1f} min of job wall time in all; the largest "
         + ", ".join(f"{b['job']} {b['s']:.0f} s" for b in sorted(bench, key=lambda b: -b['s'])[:3]) + ".",
         f"- Peak memory of a job: {max((b['max_rss_mb'] for b in bench), default=math.nan):.0f} MB.", "",
         "## The baseline's noise floor", "",
         f"Case 2 on {len(reps)} packings (bed seeds {', '.join(str(r.seed) for r in runs)}); "
         f"{len(reps) - len(flowing)} jammed or without a horizon. Own calibrated horizons: "
         + ", ".join(f"{own[p.stem]:.2f} s" for p in reps) + f"; read at their median, {t_h:.2f} s.", "",
         "| packing | " + " | ".join(q[2] for q in QUANTITIES) + " |", "|---|" + "---|" * len(QUANTITIES)]
    for name, st in states.items():
        L.append(f"| {name} | " + " | ".join(_fmt(st[q], u) for q, u, _ in QUANTITIES) + " |")
    floor = {}
    for q, _, _ in QUANTITIES:
        v = np.array([st[q] for st in states.values()], float)
        floor[q] = float(np.ptp(v) / abs(v.mean())) if v.size > 1 and v.mean() != 0 else math.nan
    L.append("| noise floor (range / mean) | " + " | ".join(f"{100 * floor[q]:.1f} %" for q, _, _ in QUANTITIES) + " |")
    mesh = {f: R / f"convergence/cases/mesh_factor-{f}.h5" for f in ("0.5", "0.25")}
    if all(p.exists() for p in mesh.values()) and "W0.15_gwl4_r0" in states:
        ref = state(Run(mesh["0.25"]), t_h)
        L += ["", "## The fluid mesh at the kernel porosity", "",
              f"Case 2 on the first packing with both fluid-cell sizes x1 (the default), x0.5 and x0.25 "
              f"(`seepage.cell_far_diameters`, `cell_defect_diameters`), read at {t_h:.2f} s; deviation from x0.25 "
              "beside the noise floor (or 5 % where none is measured).", "",
              "| mesh factor | " + " | ".join(q[2] for q in QUANTITIES) + " |", "|---|" + "---|" * len(QUANTITIES)]
        rows = {"1": states["W0.15_gwl4_r0"], "0.5": state(Run(mesh["0.5"]), t_h), "0.25": ref}
        for f, st in rows.items():
            cells = []
            for q, u, _ in QUANTITIES:
                if f == "0.25":
                    cells.append(_fmt(st[q], u))
                    continue
                d = (st[q] - ref[q]) / abs(ref[q]) if ref[q] else math.nan
                tol = floor[q] if math.isfinite(floor[q]) else 0.05
                cells.append(f"{100 * d:+.1f} % ({'within' if abs(d) <= max(tol, 0.05) else 'outside'})")
            L.append(f"| {f}{' (ref)' if f == '0.25' else ''} | " + " | ".join(cells) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
