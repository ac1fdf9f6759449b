"""Command-line entry points ``leakdem figures``, ``leakdem claims``, ``leakdem report`` and
``leakdem sweep``.

``add_report_parsers(subparsers)`` registers figures, claims and report, ``add_sweep_parser`` sweep;
each handler returns an exit code (0 success; bad input raises ConfigError, which the
main CLI turns into exit code 2). All four read artefacts only and never simulate.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

log = logging.getLogger("leakdem.report")

EXIT_OK = 0

_CASE_HELP = ("case artefact as NAME=PATH (repeat for every case, and per replicate, e.g. "
              "--case 2=results/default/cases/W0.15_gwl4_r0.h5); cases sharing a file count once")


def _common(p, bed_required=False):
    p.add_argument("--config", type=Path,
                   help="the profile's effective YAML config (results/<profile>/config.yaml); geometry "
                        "(m) and profile name are taken from it")
    p.add_argument("--bed", type=Path, required=bed_required, help="bed artefact (.h5, kind leakdem-bed)")
    p.add_argument("--shear", type=Path,
                   help="fitted direct-shear artefact (.h5, kind leakdem-shear; friction angle in deg, "
                        "cohesion in Pa)")
    p.add_argument("--calibration", type=Path,
                   help="direct-shear calibration artefact (.h5, kind leakdem-calibration; angles in deg) "
                        "when contact.source is calibrated; claim C1 reports its angle and micro-parameters")
    p.add_argument("--case", action="append", default=[], metavar="NAME=PATH", help=_CASE_HELP)


def _study(args):
    from ..config import load_profile
    from ..report.study import Study, parse_case_args
    cfg, _ = load_profile(args.config)
    return Study(parse_case_args(args.case), bed=args.bed, shear=args.shear, config=cfg,
                 calibration=getattr(args, "calibration", None))


def cmd_figures(args) -> int:
    from ..report.figures import make_figures
    study = _study(args)
    status = make_figures(study, args.out_dir, only=args.only or None)
    placeholders = {k: v for k, v in status.items() if v}
    print(json.dumps({"out_dir": str(args.out_dir), "figures": len(status), "placeholders": placeholders}))
    if placeholders and args.strict:
        log.error("%d figures are placeholders (--strict)", len(placeholders))
        return 1
    return EXIT_OK


def cmd_claims(args) -> int:
    from ..report.claims import (Discretisation, counted, evaluate, plot_against_horizon, write_csv, write_markdown,
                                 write_peak_location)
    from ..report.study import Missing
    study = _study(args)
    disc = Discretisation.from_csvs(args.discretisation) if args.discretisation else Discretisation()
    claims = evaluate(study, disc=disc, peak_rule=args.peak_rule)
    write_csv(claims, args.csv)
    if args.md:
        profile = study.config.get("profile")
        write_markdown(claims, args.md, title="Claims C1-C14" + (f", profile {profile}" if profile else ""),
                       study=study, peak_rule=args.peak_rule, disc=disc)
    if args.peak_location:
        write_peak_location(study, args.peak_location, peak_rule=args.peak_rule)
    if args.plot:
        try:
            plot_against_horizon(study, args.plot, disc=disc, peak_rule=args.peak_rule)
        except Missing as exc:
            # Still written, so the workflow's output exists: a figure that says why.
            from ..report.figures import placeholder
            placeholder(args.plot, "claims against the evaluation horizon", str(exc))
    first = [c for c in claims if c.horizon == claims[0].horizon]
    pred = counted(first)
    summary = {v: sum(c.verdict == v for c in pred) for v in ("reproduced", "not reproduced", "not measurable",
                                                          "not applicable")}
    for c in claims:
        log.info("%s %s (%s, %s): %s", c.id, c.verdict, c.kind, c.horizon, c.ours)
    print(json.dumps({"csv": str(args.csv), "horizon": first[0].horizon if first else "", "predictions": len(pred),
                      **summary}))
    return EXIT_OK


def cmd_report(args) -> int:
    from ..report.report import write_report
    study = _study(args)
    out = write_report(study, args.out, claims_csv=args.claims, figures_dir=args.figures_dir,
                       benchmarks_dir=args.benchmarks, config_path=args.config)
    print(json.dumps({"report": str(out)}))
    return EXIT_OK


def add_report_parsers(subparsers):
    """Register ``figures``, ``claims`` and ``report`` on an argparse subparsers object."""
    f = subparsers.add_parser(
        "figures", help="draw the paper's Figures 4-18 and the variation figures V1-V4 (PNG) from the artefacts",
        description="Draw Figures 4-18 from the bed, shear and case artefacts (not Figure 8: it "
                    "shows the paper's laboratory test, not the simulation), and Figures V1-V4 of cases with "
                    "openings away from the crown and of layered ground. Axes in SI units "
                    "(lengths m, time s with a second axis in the paper's PFC steps, stresses kPa). A "
                    "figure whose inputs are missing is written as a panel naming what is missing.")
    _common(f)
    f.add_argument("--out-dir", type=Path, required=True, help="folder for the PNG files")
    f.add_argument("--only", nargs="+", metavar="NAME", help="draw only these (e.g. fig12_peak_displacement_by_W)")
    f.add_argument("--strict", action="store_true", help="exit 1 if any figure is a placeholder")
    f.set_defaults(func=cmd_figures)

    c = subparsers.add_parser(
        "claims", help="measure claims C1-C14 on the artefacts; write claims.csv and claims.md",
        description="Evaluate claims C1-C14 (the paper's statements of its Secs. 2.2.3 (direct-shear "
                    "calibration) to 3.3.2 (groundwater level)) and the calibrated horizon's anchor H on the "
                    "artefacts (manual: Claims). Columns: horizon, t_s, kind (prediction, counted; anchor or "
                    "sanity, stated only), id, claim, paper_value, ours, uncertainty, criterion, verdict "
                    "(reproduced / not reproduced / not measurable / not applicable), the verdicts at 0.75x and "
                    "1.25x the horizon, fragile, and the verdict under the previous fixed bands. Angles in deg, "
                    "stresses in kPa, settlements in m, changes in %.")
    _common(c)
    c.add_argument("--csv", type=Path, required=True, help="output claims table (.csv)")
    c.add_argument("--md", type=Path, help="also write the table as Markdown (.md)")
    c.add_argument("--plot", type=Path, help="also draw each claim's value against the evaluation horizon (.png)")
    c.add_argument("--peak-location", type=Path,
                   help="also write where the peak vertical stress lies, by zone and over time (.md)")
    c.add_argument("--discretisation", type=Path, metavar="FILE", action="append", default=[],
                   help="discretisation errors from the particle-size ladder (.csv: quantity,rel_error,source; "
                        "quantities max_settlement, pit_width, removed_mass, peak_szz, peak_surge, shoulder_szz, "
                        "R_H, R_V, delta_HV, horizon, or change:<quantity>:<case a>/<case b> from the change "
                        "ladder; rel_error relative, 0.05 for 5 %%); repeat for several tables; without one the "
                        "discretisation error is stated as unmeasured")
    c.add_argument("--peak-rule", choices=("above_pipe", "domain"), default="above_pipe",
                   help="the peak stress that fixes the calibrated horizon and is judged by C9, C12: above_pipe "
                        "(default: measurement circles above the pipe, the paper's Figures 9, 14, 17) or domain "
                        "(the recorded largest stress cell of the box, the previous rule)")
    c.set_defaults(func=cmd_claims)

    r = subparsers.add_parser(
        "report", help="write report.md: figures, claims, cases (Table 3) and provenance",
        description="Assemble the Markdown report: claims table, cases table with model opening widths "
                    "(cm) and water levels (m), figures, and provenance (config, seeds, versions, wall "
                    "times in s from the artefacts and the Snakemake benchmark files).")
    _common(r)
    r.add_argument("--claims", type=Path, help="claims table written by `leakdem claims` (.csv)")
    r.add_argument("--figures-dir", type=Path, help="folder of the PNG figures")
    r.add_argument("--benchmarks", type=Path, help="folder of Snakemake benchmark files (.tsv; s, MB)")
    r.add_argument("--out", type=Path, required=True, help="output report (.md)")
    r.set_defaults(func=cmd_report)
    return subparsers


def cmd_sweep(args) -> int:
    from ..errors import ConfigError
    from ..report.study import Missing, parse_case_args
    from ..studies.sweep import plot_sweep, sweep_rows, write_csv
    cases = parse_case_args(args.case)
    if not cases:
        raise ConfigError("--case", None, "at least one NAME=ARTEFACT of the sweep")
    try:
        rows = sweep_rows(cases)
    except Missing as exc:
        raise ConfigError("--case", str(exc), "existing case artefacts") from None
    write_csv(rows, args.csv)
    if args.out:
        plot_sweep(rows, args.out)
    print(json.dumps({"csv": str(args.csv), "rows": len(rows), "plot": str(args.out) if args.out else None}))
    return 0


def add_sweep_parser(subparsers):
    """Register ``sweep`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep", help="tabulate and plot a parameter sweep from its case artefacts",
        description="One CSV row per case artefact (opening, water level, replicate, eroded mass, "
                    "settlement, pit, peak vertical stress, stage times, cost); SI units, listed in "
                    "leakdem.studies.sweep.COLUMNS.")
    p.add_argument("--case", action="append", default=[], metavar="NAME=PATH",
                   help="sweep case artefact as NAME=PATH, once per replicate")
    p.add_argument("--csv", required=True, type=Path, help="output table (.csv)")
    p.add_argument("--out", type=Path, help="output plot (.png): settlement and eroded mass against W, "
                                            "one line per groundwater level")
    p.set_defaults(func=cmd_sweep)
    return p
