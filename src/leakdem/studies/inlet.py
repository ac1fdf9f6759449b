"""The seepage inlet study: the baseline (case 2) under each inlet at the water table.

The paper drives its flow by "a velocity inlet at the top" whose value it does not state.
The profile's own inlet is its ``seepage.top_boundary`` (read from the effective config;
``config/config.yaml`` sets ``onset_flux``, the velocity inlet at the Darcy flux of each
case's own onset head solution, held from then on; a profile that sets none has the
schema's ``head``): the default run's baseline is that inlet's row, read from the
profile's own case. This study reruns the baseline on the profile's own bed and
calibration under each other inlet at the water table:

- ``head`` (h = gwl held on the water table) and ``onset_flux``, whichever is not the
  profile's own, one run each (neither has a free parameter);
- ``flux`` (the velocity inlet at a given Darcy flux) at multiples (``--factors``) of the
  Darcy flux that carries the default run's inflow (its mean over the calibrated horizon,
  over the width of the top). Where the profile's own inlet holds a flux (``onset_flux``
  or ``flux``), that reference flux is its own, so factor 1 would rerun the profile's own
  inlet: it is not run, the profile's row is that run.

``recharge`` (rain entering at the ground surface, the whole box saturated) is another
seepage problem, not an inlet at the water table, and is not run. The table gives, beside
the default run, the inflow, the shoulder surge, where the domain peak lies, the
calibrated horizon and the state there.

    python -m leakdem.studies.inlet                     # factors 1 2 5, results/default
    python -m leakdem.studies.inlet --factors 1 2 --jobs 1

Run from the repository's root (``--results`` is relative to it). Reads the profile's
``config.yaml``, ``bed.h5``, ``calibration.h5`` and its baseline
``cases/W0.15_gwl4_r0.h5``. Runs go to <results>/inlet/ (configs, cases, logs); the
table to <results>/inlet/inlet_study.md (and .csv). A finished run is not rerun.
"""
from __future__ import annotations

import argparse
import copy
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import yaml

# The inlets at the water table (leakdem.seepage.coupling.TOP_BOUNDARIES but recharge,
# which moves the top of the fluid domain to the ground surface).
INLETS = ("head", "onset_flux", "flux")
BASELINE = "cases/W0.15_gwl4_r0.h5"


def mean_inflow(run, t_end: float) -> float:
    t = run.series("t")
    q = run.series("inflow")
    ok = (t <= t_end) & np.isfinite(q) & (q > 0)
    return float(np.mean(q[ok])) if ok.any() else math.nan


def profile_inlet(cfg: dict) -> str:
    """The profile's own ``seepage.top_boundary`` (``head`` where it sets none, as the schema)."""
    return str((cfg.get("seepage") or {}).get("top_boundary", "head"))


def reference_flux(q0: float, width: float) -> float:
    """The Darcy flux (m/s) that carries an inflow ``q0`` (m^2/s) over a top ``width`` (m) wide."""
    return q0 / width


def own_top_flux(cfg: dict, flux0: float) -> float:
    """The Darcy flux (m/s) the profile's own inlet holds at its top: NaN for ``head`` (a
    fixed head), the reference flux ``flux0`` for ``onset_flux`` (the onset's inflow, held),
    the configured ``top_flux`` for ``flux``."""
    inlet = profile_inlet(cfg)
    if inlet == "onset_flux":
        return float(flux0)
    if inlet == "flux":
        return float(cfg["seepage"]["top_flux"])
    return math.nan


def plan_runs(cfg: dict, flux0: float, factors, duration_fraction: float) -> dict:
    """``{name: (config, top flux m/s or NaN)}`` of the reruns: each inlet without a free
    parameter that is not the profile's own (``head``, ``onset_flux``), then ``flux-x<f>``
    at ``f * flux0`` for each factor, but for factor 1 where the profile's own inlet holds
    that flux. Each config is the profile's with case 2 alone, one packing, the inlet set
    and ``duration_fraction`` of the profile's leakage duration."""
    from ..config import RunConfig
    inlet = profile_inlet(cfg)
    if inlet not in INLETS:
        raise ValueError(f"seepage.top_boundary {inlet!r}: the inlet study compares the inlets at the water "
                         f"table ({', '.join(INLETS)})")
    todo = [(name, name, 0.0) for name in ("head", "onset_flux") if name != inlet]
    for f in factors:
        if inlet in ("onset_flux", "flux") and math.isclose(float(f), 1.0):
            continue  # the profile's own inlet at its own flux: the default run's row
        todo.append((f"flux-x{f:g}", "flux", float(f * flux0)))
    runs = {}
    for name, top, flux in todo:
        c = copy.deepcopy(cfg)
        c["cases"] = {"2": {k: v for k, v in cfg["cases"]["2"].items() if k != "replicates"}}
        c["leakage"] = dict(c["leakage"], replicates=1)
        c["seepage"] = dict(c["seepage"], top_boundary=top, top_flux=flux)
        c["sweep"] = {}
        c["profile"] = "inlet"
        run = RunConfig.from_dict({k: v for k, v in c.items() if k in RunConfig.SECTIONS})
        c["leakage"]["duration"] = duration_fraction * run.duration() * run.time_factor()
        runs[name] = (c, flux if top == "flux" else math.nan)
    return runs


def run_case(cfg_path: Path, out: Path, folder: Path, log: Path) -> float:
    if out.exists():
        return 0.0
    t0 = time.perf_counter()
    cmd = [str(Path(sys.executable).parent / "leakdem"), "case", "--config", str(cfg_path),
           "--bed", str(folder / "bed.h5"), "--calibration", str(folder / "calibration.h5"), "--case", "2",
           "--threads", "1", "--auto-resume", "--work-dir", str(out.with_suffix(".work")), "--out", str(out)]
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OMP_WAIT_POLICY": "passive"}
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
    from ..report.claims.stress import shoulders_at
    from ..report.horizon import above_pipe_peak, calibrated_horizon, smooth, smoothed_peak, smoothing_window
    from ..report.study import Missing, Run
    r = Run(path)
    t = r.series("t")
    try:
        th = calibrated_horizon([r]).t
    except Missing:
        th = math.nan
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


def _revision(path) -> str:
    import h5py
    with h5py.File(path, "r") as f:
        return str(f.attrs.get("git_revision", ""))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=Path("results/default"), help="the profile's results folder")
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 2.0, 5.0],
                    help="multiples of the default run's mean inflow, for the flux inlet")
    ap.add_argument("--jobs", type=int, default=2, help="runs side by side (one core each)")
    ap.add_argument("--duration-fraction", type=float, default=0.5,
                    help="fraction of the profile's leakage duration each run lasts")
    args = ap.parse_args(argv)
    folder = args.results
    from ..io import run_output_fields, run_output_header
    from ..report.horizon import calibrated_horizon
    from ..report.study import Run
    cfg = yaml.safe_load((folder / "config.yaml").read_text())
    base_path = folder / BASELINE
    base = Run(base_path)
    th = calibrated_horizon([base]).t
    width = float(cfg["geometry"]["width"])
    q0 = mean_inflow(base, th)
    flux0 = reference_flux(q0, width)
    inlet = profile_inlet(cfg)
    out_dir = folder / "inlet"
    for sub in ("configs", "cases", "logs"):
        (out_dir / sub).mkdir(parents=True, exist_ok=True)
    runs = {}
    for name, (c, flux) in plan_runs(cfg, flux0, args.factors, args.duration_fraction).items():
        p = out_dir / "configs" / f"{name}.yaml"
        p.write_text(yaml.safe_dump(c, sort_keys=False))
        runs[name] = (p, out_dir / "cases" / f"{name}.h5", out_dir / "logs" / f"{name}.log", flux)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        walls = dict(zip(runs, pool.map(lambda v: run_case(v[0], v[1], folder, v[2]), runs.values())))
    g = cfg["geometry"]
    rows = [dict(summarise(f"{inlet} (default)", base_path, folder, g), top_flux_ms=own_top_flux(cfg, flux0),
                 wall_s=math.nan)]
    for name, (p, out, log, flux) in runs.items():
        row = summarise(name, out, folder, g)
        if name == "onset_flux":
            flux = reference_flux(row["inflow_m2s"], width)  # the onset's flux, held
        rows.append(dict(row, top_flux_ms=flux, wall_s=walls[name]))
    import pandas as pd
    df = pd.DataFrame(rows)
    for k, v in run_output_fields().items():
        df[k] = v
    df.to_csv(out_dir / "inlet_study.csv", index=False)
    command = (f"python -m leakdem.studies.inlet --results {folder} --factors "
               f"{' '.join(format(f, 'g') for f in args.factors)} --jobs {args.jobs} "
               f"--duration-fraction {args.duration_fraction:g}")
    revisions = [base.attrs.get("git_revision", "")] + [_revision(out) for _, out, _, _ in runs.values()]
    others = [n for n in ("head", "onset_flux") if n != inlet]
    skipped = inlet in ("onset_flux", "flux") and any(math.isclose(float(f), 1.0) for f in args.factors)
    lines = ["# Seepage inlet study (baseline, case 2)", "", *run_output_header(command, revisions),
             f"The profile's own inlet, `top_boundary: {inlet}` (the default run's baseline), beside "
             + " and ".join([f"`{n}`" for n in others] + [
                 "`flux` at multiples of the Darcy flux that carries the default run's mean inflow over its "
                 f"calibrated horizon ({q0:.3g} m^2/s over the {width:g} m top: {flux0:.3g} m/s)"])
             + (" (x1 is the profile's own inlet at its own flux: its row, not rerun)" if skipped else "")
             + f"; every run on the profile's bed (seed {cfg['bed']['seed']}) and calibration, "
             f"{args.duration_fraction:g} of the profile's leakage duration. Surges on the horizon's 1 s moving "
             "average.", "",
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
    raise SystemExit(main())
