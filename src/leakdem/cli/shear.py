"""The ``shear`` and ``calibrate`` subcommands: arguments, the profile, the scene, the artefact."""
from __future__ import annotations

import dataclasses
import json
import logging
import math
from pathlib import Path

from ..artefacts.calibration import write_calibration
from ..artefacts.shear import sample_fingerprint, write_shear, write_shear_test
from ..config import SceneConfig, ShearConfig
from ..errors import ConfigError
from ..scenes.calibration import _with_friction, calibrate, run_calibration
from ..scenes.mohr_coulomb import LAB_FRICTION_ANGLE_DEG, fit_shear, summarize
from ..scenes.shear import make_sample, rate_check_stress, run_direct_shear, run_shear_test, run_stress

log = logging.getLogger("leakdem.cli")


# ---------------------------------------------------------------------- command line
SCENE_SECTIONS = ("geometry", "particles", "contact", "dem", "bed")


def add_shear_parser(subparsers):
    """Register the ``shear`` subcommand."""
    p = subparsers.add_parser(
        "shear",
        help="direct-shear tests and their Mohr-Coulomb fit (Figure 5, claim C1); writes one HDF5 artefact",
        description=(
            "Direct shear of the model sand (SI units: stresses in Pa, lengths in m, angles in deg). "
            "Default: every normal stress of the config's shear.normal_stresses plus the half-rate "
            "check, fitted, in one artefact (kind leakdem-shear). --sigma-n: one normal stress only "
            "(kind leakdem-shear-test; one workflow job per stress). --fit: combine per-stress "
            "artefacts into the fitted artefact. --calibrate: search the contact friction (then the "
            "rolling resistance) until the fitted angle is within --tol-deg of --target-deg (default the "
            "config's calibration.target_deg)."))
    p.add_argument("--config", help="YAML config (sections geometry, particles, contact, dem, bed, shear)")
    p.add_argument("--out", required=True, type=Path, help="output artefact (.h5)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--sigma-n", type=float, metavar="PA",
                      help="run just this normal stress (Pa, e.g. 100000); writes a per-stress artefact")
    mode.add_argument("--calibrate", action="store_true",
                      help="calibration mode: adjust contact friction (and if needed rolling resistance)")
    mode.add_argument("--fit", nargs="+", type=Path, metavar="IN.h5",
                      help="combine per-stress artefacts (from --sigma-n) into the Mohr-Coulomb fit artefact")
    p.add_argument("--target-deg", type=float, default=None,
                   help="calibration target friction angle (deg; default the config's calibration.target_deg, "
                        "as 'leakdem calibrate' aims at: the paper's simulated 30.65 unless the profile sets it; "
                        f"the lab's angle is {LAB_FRICTION_ANGLE_DEG})")
    p.add_argument("--tol-deg", type=float, default=1.0, help="calibration tolerance (deg; default 1.0)")
    p.add_argument("--max-trials", type=int, default=6,
                   help="calibration trials at most (each = one test per normal stress; default 6)")
    p.add_argument("--threads", type=int, default=0, help="numba threads (0: dem.threads, else numba's default)")
    p.set_defaults(func=cmd_shear)
    return p


def load_shear_config(path):
    """``(raw, SceneConfig, ShearConfig)`` from a YAML file (or defaults for ``None``)."""
    from ..config import load_profile
    raw, run = load_profile(path)
    return raw, run.scene, run.shear


def calibration_target(args, calibration) -> float:
    """The angle ``shear --calibrate`` aims at (deg): ``--target-deg`` when given, else the
    profile's ``calibration.target_deg`` (``calibration``: its ``CalibrationConfig``), the
    same target ``leakdem calibrate`` uses."""
    return float(calibration.target_deg) if args.target_deg is None else float(args.target_deg)


def _set_threads(args, cfg):
    n = args.threads or cfg.dem.threads
    if n:
        import numba
        numba.set_num_threads(int(n))


def _print(out, summary, extra=None):
    keys = ("friction_angle_deg", "cohesion_pa", "r2", "residual_friction_angle_deg",
            "max_servo_deviation", "max_inertial_number", "rate_check_peak_change", "sample_porosity",
            "friction", "rolling_friction", "wall_seconds_per_test")
    rec = {"artefact": str(out), **{k: summary[k] for k in keys if k in summary}, **(extra or {})}
    print(json.dumps(rec, default=lambda v: v.item() if hasattr(v, "item") else str(v)))


def cmd_shear(args) -> int:
    """The ``shear`` subcommand; returns the exit code (bad input raises ConfigError)."""
    if args.fit:
        if args.config:
            raise ConfigError("--config", args.config, "no config with --fit (the inputs carry theirs)")
        tests, summary, geom, cj, inputs = fit_shear(args.fit)
        raw = json.loads(cj)
        cfg = SceneConfig.from_dict({k: raw[k] for k in SCENE_SECTIONS if k in raw})
        sc = ShearConfig.from_dict(raw.get("shear"))
        write_shear(args.out, tests, summary, cfg, sc, raw_config=raw, config_json=cj, inputs=inputs)
        _print(args.out, summary)
        return 0
    from ..config import load_profile
    raw, run = load_profile(args.config)
    cfg, sc = run.scene, run.shear
    if args.sigma_n is not None and not (math.isfinite(args.sigma_n) and args.sigma_n > 0):
        raise ConfigError("--sigma-n", args.sigma_n, "a normal stress > 0 Pa")
    target_deg = calibration_target(args, run.calibration)
    if args.calibrate:
        if not args.tol_deg > 0:
            raise ConfigError("--tol-deg", args.tol_deg, "a tolerance > 0 deg")
        if not 0 < target_deg < 90:
            raise ConfigError("--target-deg", target_deg, "an angle in (0, 90) deg")
        if args.max_trials < 1:
            raise ConfigError("--max-trials", args.max_trials, "an integer >= 1")
    _set_threads(args, cfg)
    sample = make_sample(cfg, sc)
    if args.sigma_n is not None:
        tests = run_stress(cfg, sc, args.sigma_n, sample)
        write_shear_test(args.out, tests, cfg, sc, sample, raw_config=raw)
        t = tests[0]
        print(json.dumps({"artefact": str(args.out), "sigma_n": t["sigma_n"], "peak": t["peak"],
                          "residual": t["residual"], "servo_deviation": t["sigma_max_dev"],
                          "inertial_number": t["inertial_number"], "wall_seconds": t["wall_seconds"],
                          "rate_check": len(tests) > 1}))
        return 0
    if args.calibrate:
        cal = calibrate(cfg, sc, target_deg=target_deg, tol_deg=args.tol_deg,
                        max_trials=args.max_trials, sample=sample)
        ccfg = _with_friction(cfg, cal["friction"], cal["rolling_friction"])
        tests = list(cal["trials"][cal["best"]]["tests"])
        if sc.rate_check:
            mid = rate_check_stress(sc)
            slow = run_shear_test(sample[0], sample[1], ccfg, sc, mid, velocity=0.5 * sc.shear_velocity)
            tests.append({**slow, "rate_check": True})
        summary = summarize(tests, sample[1], sc)
        summary["sample_fingerprint"] = sample_fingerprint(sample[0])
        summary["calibration_converged"] = cal["converged"]
        write_shear(args.out, tests, summary, ccfg, sc, raw_config=raw, sample=sample, calibration=cal)
        _print(args.out, summary, {"calibration_converged": cal["converged"],
                                   "n_trials": len(cal["trials"])})
        return 0 if cal["converged"] else 3
    tests, summary = run_direct_shear(cfg, sc, sample)
    summary["sample_fingerprint"] = sample_fingerprint(sample[0])
    write_shear(args.out, tests, summary, cfg, sc, raw_config=raw, sample=sample)
    _print(args.out, summary)
    return 0


def add_calibrate_parser(subparsers):
    """Register the ``calibrate`` subcommand."""
    p = subparsers.add_parser(
        "calibrate",
        help="calibrate the contact micro-parameters on the direct-shear box; writes one HDF5 artefact",
        description=(
            "Move the contact micro-parameters named in calibration.knobs (friction, rolling_friction, "
            "stiffness_ratio; in that order of search), starting from the contact section, until the "
            "direct-shear Mohr-Coulomb peak angle is within calibration.tol_deg of calibration.target_deg "
            "(deg; default the paper's simulated 30.65). Writes kind leakdem-calibration: every trial "
            "(micro-parameters, phi in deg, cohesion in Pa, R^2, peaks in Pa per normal stress), the "
            "chosen micro-parameters and whether it converged. Exit 0 also when it did not converge "
            "(the artefact says so and its best trial is chosen); claim C1 then fails."))
    p.add_argument("--config", help="YAML profile (uses sections geometry, particles, contact, dem, bed, shear, "
                                    "calibration; the whole file is checked, as the workflow checks it)")
    p.add_argument("--out", required=True, type=Path, help="output artefact (.h5)")
    p.add_argument("--threads", type=int, default=0,
                   help="cores: a trial's normal stresses are sheared side by side in that many processes of one "
                        "numba thread each (0: dem.threads; 1 or 0 without dem.threads: one after the other)")
    p.add_argument("--layer", type=int, default=None,
                   help="calibrate ground layer K (particles.layers[K], which has its own contact with source "
                        "calibrated) on a box of its own grains, starting from its contact values")
    p.set_defaults(func=cmd_calibrate)
    return p


def cmd_calibrate(args) -> int:
    from ..config import load_profile
    raw, run = load_profile(args.config)
    cfg, sc, cal = run.scene, run.shear, run.calibration
    layer = (-1, "")
    if args.layer is not None:
        from ..errors import ConfigError
        from ..scenes.calibration import calibrated_layers, layer_scene
        if args.layer not in calibrated_layers(cfg):
            raise ConfigError("--layer", args.layer, f"a ground layer with its own contact whose source is calibrated "
                              f"(here {calibrated_layers(cfg)})")
        layer = (args.layer, cfg.particles.layers[args.layer].name)
        target = cfg.particles.layers[args.layer].calibration_target_deg
        if target is not None:  # the layer's own target angle
            cal = dataclasses.replace(cal, target_deg=target)
        cfg = layer_scene(cfg, args.layer)
    # With several threads the trial's normal stresses are sheared side by side, one
    # process and one engine thread each: the box is too small to split one test well.
    n = args.threads or cfg.dem.threads
    if n:
        import numba
        numba.set_num_threads(int(n))
    res = run_calibration(cfg, sc, cal, workers=int(n) if n else 1)
    write_calibration(args.out, res, cfg, sc, cal, raw_config=raw or None, layer=layer)
    b = res["trials"][res["best"]]
    print(json.dumps({"artefact": str(args.out), "converged": res["converged"], "n_trials": len(res["trials"]),
                      "chosen": b["params"], "phi_deg": b["phi_deg"], "target_deg": res["target_deg"],
                      "tol_deg": res["tol_deg"], "wall_seconds": res["wall_seconds"],
                      "trials": [{**t["params"], "phi_deg": t["phi_deg"]} for t in res["trials"]]}))
    if not res["converged"]:
        log.warning("calibration did not converge in %d trials: best phi %.2f deg (target %.2f +- %.2f)",
                    len(res["trials"]), b["phi_deg"], res["target_deg"], res["tol_deg"])
    return 0


__all__ = ["add_shear_parser", "cmd_shear", "load_shear_config", "calibration_target", "add_calibrate_parser",
           "cmd_calibrate"]
