"""The change ladder: each change between two cases that the claims judge, carried to scale 1.

The claims judge changes between cases (a deeper water table's settlement over the dry
one's, the widest opening's over the narrowest's) on paired packings at the profile's
particle scale. A bias of the coarse disks that both cases share cancels in their ratio; one
that differs does not, and only runs of both cases at several scales can tell which. The
change ladder runs ``ladder.change_cases`` beside the ladder's case at the rungs
``ladder.change_particle_scale``, on the same packings (bed seeds bed.seed + k, one bed per
rung and packing), and reads every case of a rung at that rung's calibrated horizon (the
claims' rule on the rung's baseline packings), so each rung is read as the claims read a
profile at its scale.

For every pair of cases the claims compare and every quantity they compare it on, the
change's ratio rho = a / b is taken packing by packing; its mean over a rung's paired
packings is carried to scale 1 by a weighted line in s through the finest three rungs (as
:func:`leakdem.studies.ladder.extrapolate` carries the baseline's values: first-order
Richardson, the rung means weighted by their standard errors, the intercept's uncertainty
from those errors and from the rung means' scatter about the line). The profile rung's
deviation from it, |rho_profile - rho_1| / |rho_profile|, is written as
``change_discretisation.csv`` rows ``change:<quantity>:<case a>/<case b>`` (cases named by
opening and water table, ``W0.17_gwl4``), which the claims take as that change's
discretisation error. The slope says whether the ratio moves with the scale; a case's
absolute value is the baseline's value times the ratio, so its error is the baseline's
and the ratio's in quadrature.
"""
from __future__ import annotations

import csv
import datetime
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from ..errors import ConfigError
from ..report.claims.uncertainty import case_label

__all__ = ["QUANTITIES", "pair_label", "case_label", "claim_pairs", "rung_changes", "extrapolate_change",
           "summarise", "write_outputs"]

LEVEL = 0.90
# The quantities the claims compare between cases, read as the claims read them.
QUANTITIES = {
    "max_settlement": "largest settlement",
    "removed_mass": "eroded mass",
    "peak_surge": "surge of the peak above the pipe",
    "peak_szz": "peak above the pipe at the horizon",
    "R_H": "horizontal contacts retained",
    "R_V": "vertical contacts retained",
    "delta_HV": "R_V - R_H",
}
NAME = re.compile(r"^(?:c(?P<case>[^-]+)-)?s(?P<scale>[0-9.]+)-r(?P<k>[0-9]+)$")


def pair_label(a: str, b: str) -> str:
    return f"{a}/{b}"


def _read(quantity: str, run, t: float, rule: str) -> float:
    from ..report.claims.core import peak_at, peak_surge, retention, settlement
    if quantity == "max_settlement":
        return settlement(run, t)
    if quantity == "removed_mass":
        return run.at("removed_mass", t)
    if quantity == "peak_surge":
        return peak_surge(run, t, rule)
    if quantity == "peak_szz":
        return peak_at(run, t, rule)
    if not run.has("fabric/counts_domain"):
        return math.nan
    idx = {"R_H": 1, "R_V": 2, "delta_HV": 3}[quantity]
    return retention(run, t)[idx]


def claim_pairs(cases: dict, baseline: str) -> list[tuple[str, str, str]]:
    """``[(case a, case b, what)]``: the changes the claims judge, from the profile's cases
    (``{name: {defect_width, gwl}}``): the widest over the narrowest opening at the
    baseline's water table (C7, C9), the baseline's water table over the dry case and over
    the middle one (C11, C13), and the other water tables over the baseline's (C12's values
    as the baseline's times a ratio)."""
    b = cases[baseline]
    # One case per opening and water table (a repeat of the baseline, Table 3's case 6, is the baseline).
    unique = {}
    for c in [baseline] + [c for c in cases if c != baseline]:
        unique.setdefault((round(cases[c]["defect_width"], 9), round(cases[c]["gwl"], 9)), c)
    names = list(unique.values())
    by_w = sorted((c for c in names if math.isclose(cases[c]["gwl"], b["gwl"])), key=lambda c: cases[c]["defect_width"])
    by_g = sorted((c for c in names if math.isclose(cases[c]["defect_width"], b["defect_width"])),
                  key=lambda c: cases[c]["gwl"])
    out = []
    if len(by_w) >= 2:
        out.append((by_w[-1], by_w[0], "widest over narrowest opening (C7, C9)"))
    dry = [c for c in by_g if cases[c]["gwl"] <= 0]
    wet = [c for c in by_g if cases[c]["gwl"] > 0]
    if dry and len(wet) >= 2:
        top, mid = wet[-1], wet[0]
        out.append((top, dry[0], "deepest water table over the dry case (C11, C13)"))
        out.append((top, mid, "deepest water table over the middle one (C11)"))
        out.append((mid, top, "middle water table over the deepest (C12)"))
        out.append((dry[0], top, "dry case over the deepest water table (C12)"))
    return out


@dataclass
class RungRun:
    name: str
    case: str
    scale: float
    packing: int
    run: object
    jammed: bool


def rung_changes(runs: list[RungRun], baseline: str, pairs, labels: dict, rule: str) -> dict:
    """For one rung: its calibrated horizon and, for every pair and quantity, the ratios
    a / b on the packings where both flowed and lasted to the horizon."""
    from ..report.horizon import calibrated_horizon
    from ..report.study import Missing
    base = [r.run for r in runs if r.case == baseline and not r.jammed]
    try:
        t = calibrated_horizon(base, rule=rule).t if base else math.nan
    except Missing:
        t = math.nan
    by = {(r.case, r.packing): r for r in runs}
    packings = sorted({r.packing for r in runs})
    out = {"t": t, "jams": {c: sum(r.jammed for r in runs if r.case == c) for c in sorted({r.case for r in runs})},
           "changes": {}}
    for a, b, _ in pairs:
        for q in QUANTITIES:
            ratios = []
            for k in packings:
                ra, rb = by.get((a, k)), by.get((b, k))
                if ra is None or rb is None or ra.jammed or rb.jammed or not math.isfinite(t):
                    continue
                if t > float(ra.run.series("t")[-1]) or t > float(rb.run.series("t")[-1]):
                    continue
                va, vb = _read(q, ra.run, t, rule), _read(q, rb.run, t, rule)
                if math.isfinite(va) and math.isfinite(vb) and vb != 0:
                    ratios.append(va / vb)
            out["changes"][(labels[a], labels[b], q)] = np.array(ratios, float)
    return out


def _mean_se(v: np.ndarray) -> tuple[float, float, float]:
    if v.size == 0:
        return math.nan, math.nan, math.nan
    sd = float(v.std(ddof=1)) if v.size > 1 else math.nan
    return float(v.mean()), sd, sd / math.sqrt(v.size) if v.size > 1 else math.nan


def extrapolate_change(points: list[tuple[float, float, float]], n_finest: int = 3) -> dict:
    """``rho`` at scale 1 from a line in s through the finest ``n_finest`` rungs.

    ``points``: ``(scale, mean ratio, its standard error)``. The rung means are weighted by
    1 / se^2 (a rung without an se takes the median of the others); ``u`` combines the
    propagated errors with the scatter of the means about the line (where three rungs or
    more leave a degree of freedom). ``slope_se`` is the slope's error the same way;
    ``moves`` whether the slope's 90 % interval excludes zero."""
    pts = sorted((p for p in points if math.isfinite(p[1])), key=lambda p: p[0])[:n_finest]
    nan = {"value": math.nan, "u": math.nan, "slope": math.nan, "slope_se": math.nan, "rungs": [p[0] for p in pts],
           "moves": None}
    if len(pts) < 2:
        return nan
    s = np.array([p[0] for p in pts], float)
    y = np.array([p[1] for p in pts], float)
    se = np.array([p[2] for p in pts], float)
    good = se[np.isfinite(se) & (se > 0)]
    if good.size == 0:
        return nan
    se = np.where(np.isfinite(se) & (se > 0), se, float(np.median(good)))
    A = np.stack([np.ones_like(s), s - 1.0], axis=1)
    W = np.diag(1.0 / se ** 2)
    cov = np.linalg.inv(A.T @ W @ A)
    coef = cov @ A.T @ W @ y
    var0, var1 = float(cov[0, 0]), float(cov[1, 1])
    dof = len(pts) - 2
    if dof > 0:
        res = y - A @ coef
        cov_u = float(res @ res) / dof * np.linalg.inv(A.T @ A)
        var0 += float(cov_u[0, 0])
        var1 += float(cov_u[1, 1])
    slope_se = math.sqrt(var1)
    z = float(stats.norm.ppf(0.5 * (1.0 + LEVEL)))
    return {"value": float(coef[0]), "u": math.sqrt(var0), "slope": float(coef[1]), "slope_se": slope_se,
            "rungs": [float(x) for x in s], "moves": bool(abs(coef[1]) > z * slope_se)}


def summarise(by_rung: dict, profile_scale: float) -> dict:
    """``{(a, b, q): {"rungs": {scale: (mean, sd, n)}, "extrapolated": ..., "profile": rho,
    "rel_error": |rho_profile - rho_1| / |rho_profile|}}``."""
    keys = sorted({k for r in by_rung.values() for k in r["changes"]})
    out = {}
    for key in keys:
        rungs, pts = {}, []
        for s in sorted(by_rung, reverse=True):
            v = by_rung[s]["changes"].get(key, np.array([]))
            m, sd, se = _mean_se(v)
            rungs[s] = (m, sd, int(v.size))
            pts.append((s, m, se))
        e = extrapolate_change(pts)
        prof = [s for s in rungs if math.isclose(s, profile_scale)]
        rho_p = rungs[prof[0]][0] if prof else math.nan
        rel = abs(rho_p - e["value"]) / abs(rho_p) if math.isfinite(rho_p) and math.isfinite(e["value"]) and rho_p \
            else math.nan
        out[key] = {"rungs": rungs, "extrapolated": e, "profile": rho_p, "rel_error": rel}
    return out


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` whole or not at all (a temporary file beside it, then renamed)."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _g(x, fmt=".3f"):
    return "-" if x is None or not math.isfinite(x) else format(x, fmt)


def _csv_text(columns, rows) -> str:
    """CSV text of ``rows`` (dicts) under ``columns``, as ``atomic_write_text`` writes it."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_outputs(by_rung: dict, summary: dict, pairs_text: dict, out_dir: Path, profile_scale: float,
                  command: str, borrowed=None, revisions=(), borrowed_path=None) -> dict:
    """change_ladder.csv (every rung, pair and quantity; scale 1 extrapolated),
    change_discretisation.csv (the claims' rows) and change_ladder.md."""
    from ..report.claims.uncertainty import CHANGE_PREFIX
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for (a, b, q), d in summary.items():
        for s, (m, sd, n) in d["rungs"].items():
            rows.append({"pair": pair_label(a, b), "quantity": q, "scale": s, "n": n, "ratio_mean": m, "ratio_sd": sd,
                         "u": math.nan, "slope": math.nan, "slope_se": math.nan})
        e = d["extrapolated"]
        rows.append({"pair": pair_label(a, b), "quantity": q, "scale": 1.0, "n": 0, "ratio_mean": e["value"],
                     "ratio_sd": math.nan, "u": e["u"], "slope": e["slope"], "slope_se": e["slope_se"]})
    from ..io import run_output_fields
    prov = run_output_fields()  # every row: the date, revision and machine of this table
    rows = [{**r, **prov} for r in rows]
    cols = list(rows[0]) if rows else ["pair", "quantity", "scale"]
    atomic_write_text(out_dir / "change_ladder.csv", _csv_text(cols, rows))
    disc = []
    for (a, b, q), d in summary.items():
        if math.isfinite(d["rel_error"]):
            rungs = ", ".join(f"{s:g}" for s in d["extrapolated"]["rungs"])
            disc.append({"quantity": f"{CHANGE_PREFIX}{q}:{pair_label(a, b)}", "rel_error": float(d["rel_error"]),
                         "source": f"change ladder: particle_scale {profile_scale:g} against the line through "
                                   f"scales {rungs} at 1", **prov})
    atomic_write_text(out_dir / "change_discretisation.csv",
                      _csv_text(["quantity", "rel_error", "source", *prov], disc))
    md = _markdown(by_rung, summary, pairs_text, profile_scale, command, borrowed, revisions, borrowed_path)
    atomic_write_text(out_dir / "change_ladder.md", md)
    return {"csv": out_dir / "change_ladder.csv", "md": out_dir / "change_ladder.md",
            "disc": out_dir / "change_discretisation.csv"}


def _markdown(by_rung, summary, pairs_text, profile_scale, command, borrowed, revisions, borrowed_path=None) -> str:
    from ..io import run_output_header
    scales = sorted(by_rung, reverse=True)
    lines = ["# The change ladder: each change's discretisation error, measured", "",
             *run_output_header(command, revisions),
             "Every case of a rung on the same packings, read at the rung's calibrated horizon (the claims' rule on "
             "the rung's baseline packings). A change is the ratio rho = a / b packing by packing; its rung mean is "
             "carried to scale 1 by a weighted line in s through the finest three rungs. The error is the profile "
             f"rung's (scale {profile_scale:g}) deviation from that line's value at 1, relative to the profile's "
             "ratio; the claims widen the change's intervals by it. 'moves' says whether the slope's 90 % interval "
             "excludes zero.", "",
             "## The rungs", "", "| scale | horizon (scaled s) | horizon (paper s) | jams per case |", "|---|---|---|---|"]
    for s in scales:
        r = by_rung[s]
        jams = ", ".join(f"{c}: {n}" for c, n in r["jams"].items())
        lines.append(f"| {s:g} | {_g(r['t'])} | {_g(r['t'] * s ** 1.5, '.2f')} | {jams} |")
    lines += ["", "## Each change", ""]
    head = "| pair | quantity | " + " | ".join(f"rho at {s:g} (n)" for s in scales) + \
        " | rho at 1 +- u | slope per unit s | moves | error at the profile | borrowed before |"
    lines += [head, "|" + "---|" * (len(scales) + 7)]
    for (a, b, q), d in summary.items():
        e = d["extrapolated"]
        cells = [f"{_g(m)} ({n})" for m, _, n in (d["rungs"][s] for s in scales)]
        moves = "-" if e["moves"] is None else ("yes" if e["moves"] else "no")
        bq = borrowed.get(q) if borrowed is not None else None
        lines.append(f"| {pair_label(a, b)} | {q} | " + " | ".join(cells) +
                     f" | {_g(e['value'])} +- {_g(e['u'])} | {_g(e['slope'], '+.4f')} +- {_g(e['slope_se'], '.4f')} | "
                     f"{moves} | {_g(100 * d['rel_error'], '.1f')} % | {_g(100 * bq, '.1f') + ' %' if bq else '-'} |")
    lines += ["", "Pairs: " + "; ".join(f"{k}: {v}" for k, v in pairs_text.items()) + ".", "",
              "'borrowed before': the baseline's absolute discretisation error of the quantity (the ladder's table the "
              "claims used for a change until its own was measured" + (f": {borrowed_path}" if borrowed_path else "")
              + "), where that table has the quantity.", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------------- CLI
def add_change_ladder_parser(sub) -> None:
    from ..helpformat import HelpFormatter
    from .convergence import add_study_arguments
    c = sub.add_parser(
        "change-ladder", help="carry each change between cases down the particle-size ladder",
        formatter_class=HelpFormatter,
        description="The change ladder (workflow target `change_ladder`): every case of ladder.change_cases beside "
                    "the ladder's case on the same packings at the rungs ladder.change_particle_scale, each change "
                    "the claims judge read per packing at each rung's calibrated horizon and carried to scale 1. "
                    "Writes change_ladder.csv, change_ladder.md and change_discretisation.csv.")
    add_study_arguments(c, "c1-s5-r0", "change_ladder.csv, change_ladder.md and change_discretisation.csv")
    c.add_argument("--borrowed", type=Path,
                   help="the discretisation table the claims used before (quantity,rel_error,source), shown beside")
    c.set_defaults(func=cmd_change_ladder)


def cmd_change_ladder(args) -> int:
    import sys

    import yaml

    from ..report.claims.core import DEFAULT_PEAK_RULE
    from ..report.claims.uncertainty import Discretisation
    from .ladder import LadderConfig, plan_change_ladder, plan_ladder
    from ..report.study import Run
    config = yaml.safe_load(Path(args.config).read_text())
    lad = LadderConfig.from_dict(config.get("ladder"))
    plan = {**plan_ladder(config, lad), **{n: v for n, (v, _, _) in plan_change_ladder(config, lad).items()}}
    borrowed = Discretisation.from_csv(args.borrowed).rel if args.borrowed else None
    runs, revisions = [], set()
    for item in args.run:
        name, sep, path = item.partition("=")
        m = NAME.match(name)
        if not sep or name not in plan or m is None:
            raise ConfigError("--run", item, "NAME=ARTEFACT with NAME a run of the ladder or the change ladder "
                                             "(s<scale>-r<k> or c<case>-s<scale>-r<k>)")
        if not Path(path).exists():
            raise ConfigError("--run", item, "an existing case artefact")
        r = Run(path)
        revisions.add(str(r.attrs.get("git_revision", "unknown"))[:7])
        runs.append(RungRun(name, m["case"] or lad.case, float(m["scale"]), int(m["k"]), r, bool(r.opening_jammed())))
    if not runs:
        raise ConfigError("--run", [], "the runs of the change ladder")
    cases = {c: {"defect_width": float(s["defect_width"]), "gwl": float(s["gwl"])} for c, s in config["cases"].items()}
    # A case's label comes from its own artefacts (their opening and water table), the
    # config's spec only where no run of it was given.
    labels = {c: case_label(s["defect_width"], s["gwl"]) for c, s in cases.items()}
    labels.update({r.case: case_label(r.run.W, r.run.gwl) for r in runs})
    pairs = [p for p in claim_pairs(cases, lad.case) if {p[0], p[1]} <= {r.case for r in runs}]
    if not pairs:
        raise ConfigError("--run", sorted({r.case for r in runs}), "runs of both cases of a pair the claims compare")
    rule = DEFAULT_PEAK_RULE  # the claims' default, as the claims rule reads the cases
    by_rung = {s: rung_changes([r for r in runs if r.scale == s], lad.case, pairs, labels, rule)
               for s in sorted({r.scale for r in runs}, reverse=True)}
    profile_scale = float(config["particles"]["particle_scale"])
    summary = summarise(by_rung, profile_scale)
    pairs_text = {pair_label(labels[a], labels[b]): what for a, b, what in pairs}
    from .ladder import _command
    command = _command(sys.argv)
    out = write_outputs(by_rung, summary, pairs_text, args.out_dir, profile_scale, command, borrowed, revisions,
                        args.borrowed)
    print(f"change ladder: {len(runs)} runs on {len(by_rung)} rungs; wrote {', '.join(str(p) for p in out.values())}")
    return 0
