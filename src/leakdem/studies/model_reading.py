"""The model-reading study: one physics reading of the paper against another, on the same
packings.

The paper leaves two choices open that move every result: whether its burial depth of
2.5 D is measured to the pipe's crown or to its axis, and the value of its "velocity inlet at
the top of the flow field". Each *variant* is a profile's results folder (its bed seeds are
the same as the others', so the packings pair up by seed); the study reads, per variant:

- the calibrated horizon and each packing's own;
- the higher shoulder's stress and height at 1/3, 2/3 of the horizon and at it (C4/C5's
  readings), the domain peak's surge and where it lies, settlement and eroded mass;
- the water: inflow, the opening's free-orifice bound ``W sqrt(2 g dh)`` and the inflow's
  ratio to it, Ergun's particle Reynolds number of the mean flow and of the opening's, and
  the head the inlet needs, over time (Darcy holds to Re of about 1-10; past the bound no
  porous-flow law describes the water);
- every claim's verdict on the cases the variant ran, side by side.

    leakdem model-reading --variant "axis, onset flux=results/default" \\
        --variant "axis, fixed head=results/axis_head" --out results/model_reading.md

Writes the table (Markdown, with its date, revision, machine and command) and a CSV of the
water's time series per variant.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import math
import os
import sys
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..report.claims.core import Evaluation, peak_at, peak_surge, settlement
from ..report.claims.registry import evaluate_at
from ..report.claims.stress import _c5_readings, paper_c5_heights
from ..report.horizon import DEFAULT_PEAK_RULE, horizons
from ..report.study import Missing, Run, Study

__all__ = ["Variant", "read_variants", "water_table", "write_report", "add_model_reading_parser"]

# Times (s, scaled) at which the water's state is tabulated, and the readings' fractions of
# the calibrated horizon.
WATER_TIMES = (0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0)
READINGS = ((1 / 3, "1/3"), (2 / 3, "2/3"), (1.0, "horizon"))


class Variant:
    """One results folder read as a study (every case artefact in ``cases/``)."""

    def __init__(self, label: str, folder: Path):
        self.label, self.folder = label, Path(folder)
        cases = sorted((self.folder / "cases").glob("*.h5"))
        if not cases:
            raise ConfigError("--variant", f"{label}={folder}", "a results folder with case artefacts in cases/")
        # Each artefact names its case (the claims' series need the paper's names); a case
        # sharing another's settings (case 6 = case 2) is read under the name it recorded.
        self.cases: dict = {}
        for p in cases:
            self.cases.setdefault(str(Run(p).attrs.get("case", p.stem)), []).append(p)
        for paths in self.cases.values():
            paths.sort(key=lambda q: Run(q).seed)
        if "2" not in self.cases:
            raise ConfigError("--variant", f"{label}={folder}", "a folder with the baseline (W0.15_gwl4_r*.h5)")
        bed = self.folder / "bed.h5"
        cal = self.folder / "calibration.h5"
        shear = self.folder / "shear.h5"
        self.study = Study(self.cases, bed if bed.exists() else None, shear if shear.exists() else None,
                           calibration=cal if cal.exists() else None)
        self.baseline = self.study.baseline()
        self.horizon = next(h for h in horizons(self.study, DEFAULT_PEAK_RULE) if h.name == "calibrated")
        self.ev = Evaluation(self.study, self.horizon)

    @property
    def geometry(self) -> dict:
        return self.study.geometry()

    def inlet(self) -> str:
        sp = (self.baseline.config().get("seepage") or {})
        return str(sp.get("top_boundary", "head"))


def read_variants(items) -> list[Variant]:
    out = []
    for item in items:
        if "=" not in item:
            raise ConfigError("--variant", item, "LABEL=RESULTS_FOLDER (e.g. 'axis, onset flux=results/default')")
        label, folder = item.split("=", 1)
        out.append(Variant(label.strip(), Path(folder.strip())))
    return out


def _mean_ci(ens, scale=1.0, digits=2) -> str:
    ci = ens.ci()
    if not ens.n:
        return "-"
    text = f"{ens.mean * scale:.{digits}f}"
    if ci.measured:
        text += f" [{ci.lo * scale:.{digits}f}, {ci.hi * scale:.{digits}f}]"
    return text


def state_rows(v: Variant) -> list[tuple[str, str]]:
    """``(quantity, value)`` of a variant: horizon, shoulders, domain peak, settlement."""
    ev, b, g = v.ev, v.baseline, v.geometry
    D = float(g["pipe_diameter"])
    crown = float(g["pipe_z"]) + 0.5 * D
    rows = [("pipe axis / crown z (m)", f"{g['pipe_z']:.2f} / {crown:.2f}"), ("inlet", v.inlet()),
            ("calibrated horizon (s)", f"{v.horizon.t:.3g} (packings: "
             + ", ".join(f"{x:.3g}" for x in v.horizon.replicate_times) + ")")]
    for frac, lab in READINGS:
        t = frac * v.horizon.t
        p = ev.values(lambda r, tt: _c5_readings(r, v.horizon.t, g)["vals"][lab][0], b, t)
        z = ev.values(lambda r, tt: _c5_readings(r, v.horizon.t, g)["vals"][lab][1], b, t)
        where = "at the horizon" if lab == "horizon" else f"at {lab} of the horizon"
        rows.append((f"higher shoulder {where}: kPa; z (m); D above the crown",
                     f"{_mean_ci(p, 1e-3, 1)}; {_mean_ci(z)}; {(z.mean - crown) / D:.2f}"))
    zp = paper_c5_heights(g)
    rows.append(("the paper's shoulder on this geometry", f"77 -> 69 kPa at z {zp[0]:.2f} -> {zp[1]:.2f} m "
                 f"({(zp[0] - crown) / D:.2f} -> {(zp[1] - crown) / D:.2f} D above the crown)"))
    surge = ev.values(lambda r, t: peak_surge(r, t), b)
    final = ev.values(lambda r, t: peak_at(r, t), b)
    zpk = ev.values(lambda r, t: r.at("peak_szz_z", t), b)
    rows += [("domain peak above the pipe: surge -> at the horizon (kPa)",
              f"{_mean_ci(surge, 1e-3, 1)} -> {_mean_ci(final, 1e-3, 1)}"),
             ("recorded domain peak's z at the horizon (m)", _mean_ci(zpk)),
             ("max settlement at the horizon (m)", _mean_ci(ev.values(settlement, b), 1, 3)),
             ("eroded mass at the horizon (kg/m)", _mean_ci(ev.values(lambda r, t: r.at("removed_mass", t), b), 1, 0))]
    return rows


def water_table(v: Variant) -> list[dict]:
    """The baseline's water over time, mean over its packings that reach each time."""
    rows = []
    runs = [r for r in v.ev.packings(v.baseline) if r is not None]
    if not runs or not v.baseline.water:
        return rows
    for t in WATER_TIMES:
        live = [r for r in runs if float(r.series("t")[-1]) >= t - 1e-9]
        if not live:
            continue
        row = {"variant": v.label, "t_s": t, "packings": len(live)}
        for name in ("inflow", "orifice_ratio", "re_mean", "re_opening", "top_head"):
            vals = [r.at(name, t) for r in live if r.has(f"series/{name}")]
            row[name] = float(np.mean(vals)) if vals else math.nan
        rows.append(row)
    return rows


def _fmt(x, digits=3):
    return "-" if not math.isfinite(x) else f"{x:.{digits}g}"


def write_report(variants: list[Variant], out: Path, command: str) -> Path:
    from ..io import git_revision, host_cpu
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    made = sorted({f"{str(r.attrs.get('git_revision', 'unknown'))[:7]}" for v in variants
                   for r in v.study.replicates(v.baseline)})
    lines = ["# The paper's model, read two ways: where the pipe sits and what drives the water", "",
             f"- date: {datetime.date.today().isoformat()}", f"- revision: {git_revision()[:7]} (the report); "
             f"artefacts computed at {', '.join(made)}",
             f"- machine: {os.cpu_count()} cores, {host_cpu()['cpu']}", f"- command: `{command}`", "",
             "Each variant is a profile's results on the same bed seeds (packings pair by seed). Values are means "
             "over the flowing packings with their 90 % confidence interval in brackets.", "",
             "## The baseline (case 2) in each reading", "",
             "| quantity | " + " | ".join(v.label for v in variants) + " |", "|---|" + "---|" * len(variants)]
    tables = [dict(state_rows(v)) for v in variants]
    for key in tables[0]:
        lines.append(f"| {key} | " + " | ".join(t.get(key, "-") for t in tables) + " |")
    lines += ["", "## The water over time (baseline, mean over packings)", "",
              "Inflow against what the opening could pass as a free orifice under the whole head, W sqrt(2 g (gwl - "
              "z_defect)); Re = rho_w |q| d_p / (mu (1 - n)), Ergun's particle Reynolds number (Darcy's law holds to "
              "about 1-10).", "",
              "| variant | t (s) | packings | inflow (m^2/s) | inflow / orifice bound | Re, mean | Re, opening | "
              "head on the inlet (m) |", "|---|---|---|---|---|---|---|---|"]
    water = [row for v in variants for row in water_table(v)]
    for r in water:
        lines.append(f"| {r['variant']} | {r['t_s']:g} | {r['packings']} | {_fmt(r['inflow'])} | "
                     f"{_fmt(r['orifice_ratio'])} | {_fmt(r['re_mean'])} | {_fmt(r['re_opening'])} | "
                     f"{_fmt(r['top_head'])} |")
    lines += ["", "## Every claim, side by side (at each variant's calibrated horizon)", "",
              "A claim that needs cases a variant did not run is not measurable there.", "",
              "| id | " + " | ".join(v.label for v in variants) + " |", "|---|" + "---|" * len(variants)]
    verdicts = []
    for v in variants:
        try:
            cs = evaluate_at(v.study, v.horizon, fragility=False)
        except Missing as exc:
            cs = []
            print(f"{v.label}: {exc}", file=sys.stderr)
        verdicts.append({c.id: c.verdict + (" (past the bound)" if c.darcy.startswith("past") else "") for c in cs})
    for cid in verdicts[0]:
        lines.append(f"| {cid} | " + " | ".join(vd.get(cid, "-") for vd in verdicts) + " |")
    lines.append("")
    out.write_text("\n".join(lines))
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        from ..io import run_output_fields
        prov = run_output_fields()  # every row: the date, revision and machine of this table
        w = csv.DictWriter(f, fieldnames=["variant", "t_s", "packings", "inflow", "orifice_ratio", "re_mean",
                                          "re_opening", "top_head", *prov])
        w.writeheader()
        w.writerows({**r, **prov} for r in water)
    return out


def cmd_model_reading(args) -> int:
    variants = read_variants(args.variant)
    cmd = "leakdem model-reading " + " ".join(f"--variant '{x}'" for x in args.variant) + f" --out {args.out}"
    path = write_report(variants, args.out, cmd)
    print(path)
    return 0


def add_model_reading_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("model-reading", help="one reading of the paper's model against another, on the same packings",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--variant", action="append", required=True,
                   help="LABEL=RESULTS_FOLDER, repeated (e.g. 'axis, onset flux=results/default')")
    p.add_argument("--out", type=Path, default=Path("results/model_reading.md"), help="the Markdown table")
    p.set_defaults(func=cmd_model_reading)
    return p
