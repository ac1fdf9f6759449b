"""The seepage inlet study: the baseline (case 2) with the paper's velocity inlet.

The paper drives its flow by "a velocity inlet at the top" whose value it does not state;
leakdem's default fixes the head at the water table. This study reruns the baseline on
the profile's own bed and calibration with ``seepage.top_boundary: flux`` at the Darcy
flux that carries the default run's inflow (its mean over the calibrated horizon) and at
multiples of it, and tabulates, beside the default run, the inflow, the shoulder surge,
where the domain peak lies, the calibrated horizon and the state there.

    python benchmarks/inlet_study.py                     # factors 1 2 5, results/default
    python benchmarks/inlet_study.py --factors 1 2 --jobs 1

Runs go to results/<profile>/inlet/ (configs, cases, logs); the table to
results/<profile>/inlet/inlet_study.md (and .csv). A finished run is not rerun.
"""
from __future__ import annotations

import argparse
import copy
import math
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]


def mean_inflow(run, t_end: float) -> float:
    t = run.series("t")
    q = run.series("inflow")
    ok = (t <= t_end) & np.isfinite(q) & (q > 0)
    return float(np.mean(q[ok])) if ok.any() else math.nan


def run_case(cfg_path: Path, out: Path, folder: Path, log: Path) -> float:
    if out.exists():
        return 0.0
    t0 = time.perf_counter()
    cmd = [str(Path(sys.executable).parent / "leakdem"), "case", "--config", str(cfg_path),
           "--bed", str(folder / "bed.h5"), "--calibration", str(folder / "calibration.h5"), "--case", "2",
           "--threads", "1", "--auto-resume", "--work-dir", str(out.with_suffix(".work")), "--out", str(out)]
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "passive"}
    import os
    with open(log, "w") as fh:
        subprocess.run(cmd, check=True, stdout=fh, stderr=subprocess.STDOUT, env={**os.environ, **env})
    return time.perf_counter() - t0


def zone_shares(run, g) -> dict:
    """Share of the samples whose recorded domain peak lies in each zone around the pipe."""
    x, z = run.series("peak_szz_x"), run.series("peak_szz_z")
    crown = g["pipe_z"] + 0.5 * g["pipe_diameter"]
    spring = g["pipe_z"]
    zones = {"above the crown": z > crown,
             "beside the pipe, upper half": (z <= crown) & (z > spring),
             "beside the pipe, lower half or below": z <= spring}
    n = max(len(x), 1)
    return {k: float(np.count_nonzero(v)) / n for k, v in zones.items()}


def summarise(name, path, folder, g):
    from leakdem.report.horizon import calibrated_horizon, smooth, smoothing_window
    from leakdem.report.study import Missing, Run
    r = Run(path)
    t = r.series("t")
    try:
        th = calibrated_horizon([r]).t
    except Missing:
        th = math.nan
    from leakdem.report.claims.stress import shoulders_at
    from leakdem.report.horizon import above_pipe_peak, smoothed_peak
    # The paper's shoulder surge is its peak above the pipe (77 vs 76 kPa): the horizon's
    # peak (measurement circles above the pipe), on its moving average.
    _, ys = smoothed_peak(r)
    k = int(np.nanargmax(ys))
    pk = smooth(t, r.series("peak_szz"), smoothing_window(t))
    row = {"run": name, "inflow_m2s": mean_inflow(r, th if math.isfinite(th) else t[-1]),
           "shoulder_surge_pa": float(ys[k]), "shoulder_surge_z_m": float(above_pipe_peak(r)[0].z[k]),
           "domain_peak_surge_pa": float(np.nanmax(pk)), "horizon_s": th, "jammed": bool(r.opening_jammed())}
    if math.isfinite(th):
        sh = shoulders_at(r, th, r.geometry())
        row["shoulders_at_horizon_pa"] = float(np.nanmean([sh["left"][0], sh["right"][0]]))
        row["shoulder_z_at_horizon_m"] = float(np.nanmean([sh["left"][2], sh["right"][2]]))
    for k in ("max_settlement", "removed_mass", "pit_width"):
        row[f"{k}_at_horizon"] = float(np.interp(th, t, r.series(k))) if math.isfinite(th) else math.nan
    row.update({f"peak share: {k}": v for k, v in zone_shares(r, g).items()})
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=REPO / "results/default", help="the profile's results folder")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0, 5.0],
                    help="multiples of the default run's mean inflow")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side (one core each)")
    ap.add_argument("--duration-fraction", type=float, default=0.5,
                    help="fraction of the profile's leakage duration each run lasts")
    args = ap.parse_args(argv)
    folder = args.results
    from leakdem.config import RunConfig
    from leakdem.report.horizon import calibrated_horizon
    from leakdem.report.study import Run
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    base_path = folder / "cases/W0.15_gwl4_r0.h5"
    base = Run(base_path)
    th = calibrated_horizon([base]).t
    width = float(cfg["geometry"]["width"])
    q0 = mean_inflow(base, th)
    flux0 = q0 / width
    out_dir = folder / "inlet"
    for sub in ("configs", "cases", "logs"):
        (out_dir / sub).mkdir(parents=True, exist_ok=True)
    runs = {}
    for f in args.factors:
        c = copy.deepcopy(cfg)
        c["cases"] = {"2": {k: v for k, v in cfg["cases"]["2"].items() if k != "replicates"}}
        c["leakage"] = dict(c["leakage"], replicates=1)
        c["seepage"] = dict(c["seepage"], top_boundary="flux", top_flux=float(f * flux0))
        c["sweep"] = {}
        c["profile"] = "inlet"
        run = RunConfig.from_dict({k: v for k, v in c.items() if k in RunConfig.SECTIONS})
        c["leakage"]["duration"] = args.duration_fraction * run.duration() * run.time_factor()
        name = f"flux-x{f:g}"
        p = out_dir / "configs" / f"{name}.yaml"
        p.write_text(yaml.safe_dump(c, sort_keys=False))
        runs[name] = (p, out_dir / "cases" / f"{name}.h5", out_dir / "logs" / f"{name}.log", f * flux0)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        walls = dict(zip(runs, pool.map(lambda v: run_case(v[0], v[1], folder, v[2]), runs.values())))
    g = cfg["geometry"]
    rows = [dict(summarise("head (default)", base_path, folder, g), top_flux_ms=math.nan, wall_s=math.nan)]
    for name, (p, out, log, flux) in runs.items():
        rows.append(dict(summarise(name, out, folder, g), top_flux_ms=flux, wall_s=walls[name]))
    import pandas as pd
    df = pd.DataFrame(rows)
    df.to_csv(out_dir / "inlet_study.csv", index=False)
    lines = ["# Seepage inlet study (baseline, case 2)", "",
             f"Top boundary `flux` at multiples of the Darcy flux that carries the default run's mean inflow over "
             f"its calibrated horizon ({q0:.3g} m^2/s over the {width:g} m top: {flux0:.3g} m/s); every run on the "
             f"profile's bed (seed {cfg['bed']['seed']}) and calibration, {args.duration_fraction:g} of the profile's "
             "leakage duration. Surges on the horizon's 1 s moving average.", "",
             "| run | top flux (m/s) | mean inflow (m^2/s) | shoulder surge | at z | shoulders at the horizon | at z | "
             "recorded domain peak surge | horizon | settlement there | eroded there | "
             "recorded domain peak above crown / upper half / lower half |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        shares = " / ".join(f"{100 * r[k]:.0f} %" for k in r if k.startswith("peak share"))
        lines.append(f"| {r['run']} | {r['top_flux_ms']:.3g} | {r['inflow_m2s']:.3g} | "
                     f"{r['shoulder_surge_pa'] / 1e3:.1f} kPa | {r['shoulder_surge_z_m']:.2f} m | "
                     f"{r.get('shoulders_at_horizon_pa', math.nan) / 1e3:.1f} kPa | "
                     f"{r.get('shoulder_z_at_horizon_m', math.nan):.2f} m | "
                     f"{r['domain_peak_surge_pa'] / 1e3:.1f} kPa | {r['horizon_s']:.2f} s | "
                     f"{r['max_settlement_at_horizon']:.3f} m | {r['removed_mass_at_horizon']:,.0f} kg/m | {shares} |")
    lines += ["", "The paper: shoulder surge 77 kPa at z 2.5 m, domain peak 76 kPa (Figures 9, 17)."]
    (out_dir / "inlet_study.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
