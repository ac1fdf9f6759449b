"""The ``leakdem`` command line.

Exit codes: 0 success; 2 bad input (config, arguments, artefacts, an output folder that
cannot be written) - nothing was run or written; 3 the simulation went unstable or did
not reach its target (any ``leakdem.errors.RunFailedError``: instability, a failed
seepage solve, a packing short of its target); 4 a file could not be written (a full
disk, a quota: ``leakdem.io.WriteError``, naming the path; no partial file is left, the
previous checkpoint is kept); 143 stopped by SIGTERM, 130 stopped by SIGINT
(``case``, ``bed``, ``shear``, ``calibrate``: a case writes a checkpoint of the step it
stopped at first, ``leakdem.interrupt``); 1 anything else.

Subcommands: bench, bed, case, export, info, verify here; shear and calibrate in ``cli.shear``;
figures, claims, report and sweep in ``cli.report``; convergence registers its own
(``studies.convergence``).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import sys
from pathlib import Path

from .. import __version__, interrupt
from ..errors import ConfigError, RunFailedError
from ..helpformat import HelpFormatter
from ..io import WriteError

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3
EXIT_WRITE_FAILED = 4
EXIT_SIGINT = interrupt.EXIT_STATUS[interrupt.signal.SIGINT]  # 130
EXIT_SIGTERM = interrupt.EXIT_STATUS[interrupt.signal.SIGTERM]  # 143

EXIT_CODES = (
    "exit status: 0 done; 2 bad input (config, arguments, artefacts, an output folder that cannot be "
    "written; reported before any work, nothing written); 3 the run went unstable or missed its target; "
    "4 a file could not be written (disk full: the message names the path, no partial file is left, a "
    "case's previous checkpoint is kept); 143 stopped by SIGTERM, 130 by SIGINT (Ctrl-C) (case, bed, "
    "shear, calibrate: they stop at the next safe step; a case writes a checkpoint of that step first, "
    "which --auto-resume continues from; bed, shear and calibrate keep none and start again from zero; "
    "a second signal stops at once); 1 anything else")

# Subcommands that run a scene for minutes to days: SIGTERM and SIGINT stop them cleanly.
STOPPABLE = ("case", "bed", "shear", "calibrate")
# What each of them keeps when it stops (the case's own message names its checkpoint).
STOPPED = {
    "bed": "the bed keeps no checkpoint, so the same command starts it again from zero; nothing was written",
    "shear": "a shear test keeps no checkpoint, so the same command starts it again from zero; nothing was written",
    "calibrate": "the calibration keeps no checkpoint, so the same command starts again from its first trial; "
                 "nothing was written",
}
# Output arguments whose folder must be writable before any work: (attribute, is a folder).
OUTPUTS = (("out", False), ("csv", False), ("md", False), ("plot", False), ("out_dir", True),
           ("work_dir", True))
FOLDER_OUT = ("export", "verify")  # their --out is a folder

log = logging.getLogger("leakdem")


def _setup_logging(args):
    level = logging.WARNING if args.quiet else (logging.DEBUG if args.verbose else logging.INFO)
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    from .. import progress
    progress.enable(not args.quiet)


def _threads(n):
    if n:
        import numba
        numba.set_num_threads(int(n))


def cmd_bench(args):
    from ..bench import format_table, run_benchmark, run_leakage_benchmark
    _threads(0)
    if args.leakage is not None and not args.leakage > 0.0:
        from ..errors import ConfigError
        raise ConfigError("--leakage", args.leakage, "a simulated time > 0 s")
    if args.leakage:
        for scale in args.scale:
            run_leakage_benchmark(scale, duration=args.leakage, threads=max(args.threads),
                                  cache_dir=args.cache_dir)
        return EXIT_OK
    records = []
    for scale in args.scale:
        records += run_benchmark(scale, threads=tuple(args.threads), steps=args.steps,
                                 cache_dir=args.cache_dir, opening=args.opening)
    print(format_table(records))
    if args.json:
        _write_bench_json(args.json, records)
    return EXIT_OK


def _write_bench_json(path, records) -> None:
    """The run output ``make bench`` keeps (docs/runs/bench.json): the records with the date,
    revision, machine and command that made them."""
    import datetime
    import json
    import os
    from pathlib import Path

    from ..io import git_revision, host_cpu
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = {"date": datetime.date.today().isoformat(), "revision": git_revision()[:7],
           "machine": f"{os.cpu_count()} cores, {host_cpu()['cpu']}",
           "command": "leakdem " + " ".join(sys.argv[1:]), "records": records}
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(out, indent=1, default=float) + "\n")
    os.replace(tmp, path)
    print(f"bench: wrote {path}")


def cmd_bed(args):
    from ..config import SceneConfig, load_profile
    from ..scenes.bed import GenerationError, generate_bed, write_bed
    from ..scenes.calibration import effective_config
    raw, _ = load_profile(args.config)  # the whole profile is checked, as the workflow does
    if args.seed is not None:
        # Another realisation of the same scene: the seed is part of its recorded config.
        if args.seed < 0:
            raise ConfigError("--seed", args.seed, "an integer >= 0")
        raw = dict(raw, bed=dict(raw.get("bed") or {}, seed=args.seed))
    # contact.source calibrated: the calibration's micro-parameters replace the section's.
    raw, contact_record = effective_config(raw, args.calibration, args.layer_calibration)
    cfg = SceneConfig.from_dict({k: raw[k] for k in ("geometry", "particles", "contact", "dem", "bed") if k in raw})
    _threads(cfg.dem.threads)
    try:
        sim, report = generate_bed(cfg)
    except GenerationError as exc:
        log.error("%s", exc)
        return EXIT_RUN_FAILED
    write_bed(args.out, sim, cfg, report, raw_config=raw, contact_record=contact_record)
    print(json.dumps({"artefact": str(args.out), **{k: v for k, v in report.items()}}, default=float))
    return EXIT_OK


def cmd_case(args):
    from ..config import RunConfig, load_profile
    from ..scenes.case import run_case
    from ..scenes.calibration import effective_config
    raw, _ = load_profile(args.config)  # the config as written is refused first, naming its keys
    raw, contact_record = effective_config(raw, args.calibration, args.layer_calibration)
    run = RunConfig.from_dict(raw)
    _threads(args.threads if args.threads else run.scene.dem.threads)
    summary = run_case(run, str(args.case), args.bed, args.out, resume="auto" if args.auto_resume else args.resume,
                       work_dir=args.work_dir, progress=not args.quiet, replicate=args.replicate,
                       contact_record=contact_record)
    print(json.dumps(summary, default=float))
    return EXIT_OK


def cmd_export(args):
    from ..export import export_artefact
    summary = export_artefact(args.artefact, args.out, snapshot=args.snapshot)
    print(json.dumps(summary))
    return EXIT_OK


def cmd_info(args):
    from ..export import describe, format_info
    d = describe(args.artefact)
    print(json.dumps(d, indent=1, allow_nan=False) if args.json else format_info(d))
    return EXIT_OK


def cmd_verify(args):
    from ..verify import run_gallery
    scenes = args.scenes.split(",") if args.scenes else None
    rows, walls = run_gallery(args.out, quick=args.quick, scenes=scenes, seed=args.seed,
                              log=log.info)
    failed = [r for r in rows if not r.passed]
    print((args.out / "verify.md").read_text())
    print(f"{len(rows) - len(failed)} of {len(rows)} checks pass; {sum(walls.values()):.0f} s; "
          f"table in {args.out / 'verify.csv'}")
    return EXIT_OK if not failed or not args.strict else EXIT_FAILURE


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="leakdem",
        description="CFD-DEM of sand eroding into a defective buried pipe (SI units throughout).",
        epilog=EXIT_CODES)
    ap.add_argument("--version", action="version", version=f"leakdem {__version__}")
    ap.add_argument("-q", "--quiet", action="store_true", help="only warnings and errors")
    ap.add_argument("-v", "--verbose", action="store_true", help="debug output")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")

    b = sub.add_parser(
        "bench", help="DEM throughput (particle-steps per second), static and flowing bed",
        formatter_class=HelpFormatter,
        description="Time the leakage-stage DEM step on a settled bed of the paper's 8 m x 4 m box "
                    "with the pipe: 'static' (the equilibrated bed) and 'flowing' (the same bed "
                    "draining through an opening of --opening m at the crown), for every --scale and "
                    "thread count. Prints one JSON line per measurement and a table: particles, "
                    "threads, steps, wall s, million particle-steps per second (wall and CPU), "
                    "contacts per particle, neighbour-list rebuilds, peak RSS in MB.\n\n"
                    "The first run at a scale generates and caches its settled bed in --cache-dir: "
                    "minutes (about 1-2 min at scale 2 and 10-13 min at scale 1, the paper's 146,000 "
                    "disks, on two cores); it is announced before it starts. Later runs reuse it.")
    b.add_argument("--scale", type=float, nargs="+", default=[2.0],
                   help="particle_scale values (-; 1 = the paper's 6-9 mm radii; 2 = twice as large)")
    b.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="numba thread counts to time")
    b.add_argument("--steps", type=int, default=2000, help="timed DEM steps per measurement")
    b.add_argument("--opening", type=float, default=0.4, help="pipe opening of the flowing bed (m)")
    b.add_argument("--cache-dir", default="results/bench", help="folder where settled beds are cached")
    b.add_argument("--json", type=Path, metavar="FILE",
                   help="also write the records with their date, revision, machine and command (a run output: "
                        "make bench writes docs/runs/bench.json)")
    b.add_argument("--leakage", type=float, metavar="SECONDS",
                   help="instead: run case 2 (W 15 cm, GWL 4 m, seepage on) for SECONDS of simulated time from the "
                        "cached bed at the largest --threads; prints effective particle-steps per second "
                        "(living disks x steps / wall, whole case and DEM alone), the results at the end and "
                        "peak memory")
    b.set_defaults(func=cmd_bench)

    d = sub.add_parser(
        "bed", help="generate and equilibrate the bed (Figure 4); writes one HDF5 artefact",
        formatter_class=HelpFormatter,
        description="Generate the bed of paper Figure 4: frictionless radius expansion to the "
                    "target porosity (bed.porosity), deposition under gravity with the contact "
                    "friction, levelling at geometry.height (m), and equilibration until the mean "
                    "unbalanced-force ratio is below bed.ratio_tolerance. Writes one artefact (kind "
                    "leakdem-bed): particles (m, kg/m), the complete engine state the cases start "
                    "from, porosity/coordination profiles and the vertical-stress field (Pa); every "
                    "dataset carries its units. Takes ~30 s at particle_scale 3 and ~10 min at the "
                    "paper's scale on two cores. Exit status 3 when the packing misses its target; 143 on "
                    "SIGTERM, 130 on SIGINT (stopped between two kernel calls; the bed keeps no checkpoint: "
                    "a rerun starts from zero).")
    d.add_argument("--config",
                   help="YAML profile (the bed uses sections geometry, particles, contact, dem, bed; the "
                        "whole file is checked, as the workflow checks it, and refused naming any bad key). "
                        "Without it every key takes its default (particle_scale 1: the paper's 146,000 disks)")
    d.add_argument("--out", required=True, type=Path, help="output artefact (.h5)")
    d.add_argument("--seed", type=int, help="bed seed, overriding bed.seed (a replicate's own packing)")
    d.add_argument("--calibration", type=Path, help="calibration artefact from 'leakdem calibrate' (.h5); required when "
                        "contact.source is calibrated (the default), refused with table2")
    d.add_argument("--layer-calibration", type=Path, action="append", default=[],
                   help="calibration artefact of one ground layer (from 'leakdem calibrate --layer K'); one per layer "
                        "whose own contact source is calibrated")
    d.set_defaults(func=cmd_bed)

    c = sub.add_parser(
        "case", help="run one leakage case (Table 3) from a bed; writes one HDF5 artefact",
        formatter_class=HelpFormatter,
        description="Run one leakage case of the config's 'cases' from a bed artefact: open the "
                    "pipe's defect (cases.NAME.defect_width, m), apply the Darcy seepage force when "
                    "the water table (cases.NAME.gwl, m above the model bottom) is above the crown, "
                    "and record time series (s, m, Pa, kg/m), snapshots and the removed disks. "
                    "Checkpoints go to the work dir every leakage.checkpoint_interval s of simulated "
                    "time (the two newest are kept), so an interrupted run continues with --resume. "
                    "Writes one artefact (kind leakdem-case). Exit status 2 for bad input (before any "
                    "work), 3 when the run goes unstable (last good checkpoint kept), 4 when a file cannot "
                    "be written (disk full; the previous checkpoint kept), 143 on SIGTERM and 130 on SIGINT: "
                    "the run stops at the next safe step (the next seepage check, or output sample without "
                    "water: within one output interval), writes a checkpoint of that step and exits; "
                    "--auto-resume continues from it, repeating no step.")
    c.add_argument("--config", required=True, help="YAML config (all sections; cases under 'cases')")
    c.add_argument("--bed", required=True, type=Path, help="bed artefact from 'leakdem bed' (.h5)")
    c.add_argument("--case", required=True, help="case name as in the config's 'cases' (e.g. 2)")
    c.add_argument("--out", required=True, type=Path, help="output artefact (.h5)")
    c.add_argument("--calibration", type=Path, help="calibration artefact from 'leakdem calibrate' (.h5); required when "
                        "contact.source is calibrated (the default), refused with table2")
    c.add_argument("--layer-calibration", type=Path, action="append", default=[],
                   help="calibration artefact of one ground layer (from 'leakdem calibrate --layer K'); one per layer "
                        "whose own contact source is calibrated")
    c.add_argument("--resume", action="store_true",
                   help="continue from the newest checkpoint in the work dir (refused if it was made "
                        "with other settings)")
    c.add_argument("--auto-resume", action="store_true",
                   help="continue from this case's own newest valid checkpoint in the work dir when there "
                        "is one (same settings, bed and source revision), else start afresh: what the "
                        "workflow's case jobs do, so a retried or restarted job resumes")
    c.add_argument("--work-dir", type=Path, help="checkpoints and fluid-mesh cache (default: OUT with .work "
                                                   "instead of .h5)")
    c.add_argument("--threads", type=int, default=0,
                   help="numba threads (0: the config's dem.threads, or numba's default, all cores)")
    c.add_argument("--replicate", type=int, default=0,
                   help="replicate index: 0 is the case itself; k > 0 is an independent realisation and "
                        "needs the bed of seed bed.seed + k (leakdem bed --seed)")
    c.set_defaults(func=cmd_case)

    e = sub.add_parser(
        "export", help="write VTK files for ParaView from a bed or case artefact",
        description="Write VTK XML files for ParaView: particles (.vtp; radius m, displacement m, "
                    "velocity m/s, layer, stress Pa), contact network (.vtp; normal force N/m), "
                    "seepage mesh (.vtu; head m, hydraulic gradient -, porosity -, permeability m/s) "
                    "and one .pvd time series per data set with the simulated time in s. Points are "
                    "(x, z, 0) in m: ParaView's XY view shows the section upright.")
    e.add_argument("artefact", metavar="ARTEFACT", type=Path,
                   help="bed or case artefact (.h5, kind leakdem-bed or leakdem-case)")
    e.add_argument("--out", required=True, type=Path, help="output folder (created if missing)")
    e.add_argument("--snapshot", type=int, metavar="K",
                   help="case only: export snapshot index K (0 = onset, -1 = end; default all)")
    e.set_defaults(func=cmd_export)

    i = sub.add_parser(
        "info", help="describe an artefact: kind, version, seed, config, summary, datasets",
        description="Print what a leakdem artefact holds: kind, leakdem version, seed, how it was "
                    "created, the config it came from, its summary attributes (SI units) and every "
                    "group and dataset with shape, dtype and unit. Reads metadata only.")
    i.add_argument("artefact", metavar="ARTEFACT", type=Path, help="any leakdem artefact (.h5)")
    i.add_argument("--json", action="store_true", help="machine-readable JSON (NaN written as null)")
    i.set_defaults(func=cmd_info)

    v = sub.add_parser(
        "verify", help="the verification gallery: canonical scenes measured against their laws",
        formatter_class=HelpFormatter,
        description="Run the gallery of canonical checks (restitution, Coulomb sliding, Darcy layers, "
                    "potential flow past a cylinder, fluidisation, silo discharge against Beverloo, "
                    "trapdoor arching, angle of repose against rolling resistance). Writes OUT/verify.csv "
                    "and OUT/verify.md (scene, quantity, measured, reference, tolerance, unit, pass/fail, "
                    "where the reference and band come from) and one plot per scene. The full setting "
                    "takes minutes on two cores; --quick well under two minutes.")
    v.add_argument("--quick", action="store_true", help="the short setting of every scene")
    v.add_argument("--out", type=Path, default=Path("results/verify"), help="output folder")
    v.add_argument("--scenes", help="comma-separated scene names (default all, in the registry's order)")
    v.add_argument("--seed", type=int, default=1, help="seed of every random packing and pour")
    v.add_argument("--strict", action="store_true", help="exit with status 1 when a check fails")
    v.set_defaults(func=cmd_verify)

    from ..studies.convergence import add_convergence_parser
    from ..studies.anchor import add_anchor_parser
    from ..studies.ladder import add_ladder_parser
    from ..studies.change_ladder import add_change_ladder_parser
    from ..studies.cli import add_study_parser
    from ..studies.model_reading import add_model_reading_parser
    from ..studies.pfc_circles import add_pfc_circles_parser
    from ..studies.compare_claims import add_claims_compare_parser
    from .report import add_report_parsers, add_sweep_parser
    from .shear import add_calibrate_parser, add_shear_parser
    add_shear_parser(sub)
    add_calibrate_parser(sub)
    add_report_parsers(sub)
    add_convergence_parser(sub)
    add_ladder_parser(sub)
    add_change_ladder_parser(sub)
    add_study_parser(sub)
    add_anchor_parser(sub)
    add_model_reading_parser(sub)
    add_pfc_circles_parser(sub)
    add_claims_compare_parser(sub)
    add_sweep_parser(sub)
    for parser in sub.choices.values():  # every subcommand's help ends with the exit statuses
        if not parser.epilog:
            parser.epilog = EXIT_CODES
    return ap


def check_outputs(args) -> None:
    """Refuse, before any work, an output whose folder cannot be written (``ConfigError``
    naming the option and the path): a file is created and removed in the folder, or,
    when it does not exist yet, in the nearest folder above it that does (nothing is left
    behind; a folder that is really a file, or lies under one, is refused too)."""
    from ..io import write_probe
    wanted = []
    for attr, is_folder in OUTPUTS:
        value = getattr(args, attr, None)
        if value is None or str(value) == "-":
            continue
        folder = Path(value) if is_folder or args.command in FOLDER_OUT else Path(value).parent
        wanted.append(("--" + attr.replace("_", "-"), value, folder))
    if args.command == "case" and getattr(args, "work_dir", None) is None:  # the default work dir
        wanted.append(("--work-dir", args.out.with_suffix(".work"), args.out.with_suffix(".work")))
    for option, value, folder in wanted:
        probe = folder
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        if probe.exists() and not probe.is_dir():
            raise ConfigError(option, str(value), f"a path in a folder leakdem can write into ({probe} is a file, "
                                                  f"not a folder); nothing was run")
        err = write_probe(probe)
        if err is not None:
            raise ConfigError(option, str(value), f"a path in a folder leakdem can write into (creating a file in "
                                                  f"{probe} failed: {err.strerror or err}); nothing was run")


def _stopped(args, exc) -> int:
    """Report a run stopped by a signal; returns its exit status (128 + the signal)."""
    what = exc.message or f"{args.command} stopped"
    if args.command in STOPPED:
        what = f"{args.command} stopped {exc.message}: {STOPPED[args.command]}" if exc.message else \
            f"{args.command} stopped: {STOPPED[args.command]}"
    log.error("stopped by %s: %s", exc.name, what)
    return exc.status


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return EXIT_OK
    _setup_logging(args)
    handling = interrupt.handling() if args.command in STOPPABLE else contextlib.nullcontext()
    with handling:
        try:
            check_outputs(args)
            return args.func(args)
        except BrokenPipeError:
            # Output piped into a reader that stopped early (`leakdem info x.h5 | head`): not
            # an error; silence the flush at exit that would raise again.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_OK
        except interrupt.Interrupted as exc:
            return _stopped(args, exc)
        except ConfigError as exc:
            log.error("bad input: %s", exc)
            return EXIT_BAD_INPUT
        except WriteError as exc:
            # A full disk, a quota: the path, and that nothing partial is left there.
            log.error("write failed: %s", exc)
            return EXIT_WRITE_FAILED
        except RunFailedError as exc:
            # Unstable, a seepage solve that failed, a packing short of its target (a bed's,
            # or the shear sample's): a diagnostic, not a traceback; a case keeps its last
            # good checkpoint (CaseRun.execute names it).
            log.error("run failed (%s): %s", type(exc).__name__, exc)
            return EXIT_RUN_FAILED
        except Exception as exc:
            sig = interrupt.requested()
            if sig is None:
                raise
            # Ended by what the signal did elsewhere (a worker process it stopped, say).
            return _stopped(args, interrupt.Interrupted(sig, f"(then {type(exc).__name__}: {exc})"))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
