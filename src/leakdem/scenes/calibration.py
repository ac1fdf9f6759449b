"""The direct-shear calibration that feeds the chain (paper Sec. 2.3).

The paper adjusted its contact micro-parameters until PFC's direct-shear angle matched;
``leakdem calibrate`` does the same on the shear box of ``leakdem shear`` (section
``shear``), moving the knobs of section ``calibration`` (friction, rolling_friction,
stiffness_ratio, in the configured order) from the contact section's values until the
Mohr-Coulomb peak angle is within ``calibration.tol_deg`` of ``calibration.target_deg``
(default the paper's simulated 30.65 deg). Its artefact (kind ``leakdem-calibration``)
holds every trial (micro-parameters, fitted phi, cohesion, R^2, peaks per normal stress),
the chosen micro-parameters, the converged flag, the target and the tolerance.

With ``contact.source: calibrated`` (the default) the bed and every case take this
artefact (``--calibration``) and use its micro-parameters in place of the contact
section's friction, rolling_friction and stiffness_ratio (``effective_config``); with
``contact.source: table2`` they use the contact section as written (the paper's Table 2)
and take no calibration.
"""
from __future__ import annotations

import copy
import dataclasses
import logging
import math
import time

import numpy as np

from ..artefacts import CALIBRATION as KIND
from ..artefacts.calibration import read_calibration, write_calibration
from ..artefacts.shear import sample_fingerprint
from ..config import CALIBRATION_KNOBS, CalibrationConfig, SceneConfig, ShearConfig
from ..dem.model import ContactModel
from .. import interrupt
from ..errors import ConfigError
from .mohr_coulomb import LAB_FRICTION_ANGLE_DEG, mohr_coulomb
from .bed import per_layer_contact, scene_materials
from .shear import make_sample, run_shear_test

log = logging.getLogger(__name__)

PHI_FRICTIONLESS_DEG = 10.0  # first-guess anchor of the calibration search (see calibrate)


def _with_friction(cfg: SceneConfig, mu: float, mu_r: float) -> SceneConfig:
    return _with_params(cfg, {"friction": mu, "rolling_friction": mu_r})


def _with_params(cfg: SceneConfig, params: dict) -> SceneConfig:
    """``cfg`` with the contact micro-parameters in ``params`` (knob name -> value)."""
    return dataclasses.replace(cfg, contact=dataclasses.replace(
        cfg.contact, **{k: float(v) for k, v in params.items()}))


# The sign of d(phi)/d(knob) assumed for a knob's first step when nothing is known yet
# (more friction or rolling resistance: stronger; a larger kn/ks: softer in shear, so
# weaker); after two trials the measured slope takes over. Friction also has an anchor:
# the angle a frictionless packing would give.
KNOB_DIRECTION = {"friction": 1.0, "rolling_friction": 1.0, "stiffness_ratio": -1.0}


KNOB_ANCHOR = {"friction": PHI_FRICTIONLESS_DEG}


def _next_guess(pts, target, x_now, lo, hi, phi_floor=None, direction=1.0):
    """Next trial value of a knob from the trials ``pts = [(x, phi)]`` so far.

    Bracketed: regula falsi on the closest bracket. One side only: the secant through the
    two closest trials when their slope has the expected sign ``direction``; otherwise,
    with an anchor ``phi_floor`` (the angle at x = 0), the line through the closest trial
    and ``(0, phi_floor)``; without one, a fixed step the expected way (x 1.5 or at
    least + 0.1 to raise the angle along ``direction``, x 0.5 the other way). Steps are
    limited to a factor 3; the result is clamped to ``[lo, hi]``. Deterministic."""
    below = [p for p in pts if p[1] < target]
    above = [p for p in pts if p[1] > target]
    if below and above:
        a = max(below, key=lambda p: p[1])
        b = min(above, key=lambda p: p[1])
        x = a[0] + (target - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
    else:
        near = sorted(pts, key=lambda p: abs(p[1] - target))[:2]
        slope = ((near[0][1] - near[1][1]) / (near[0][0] - near[1][0])
                 if len(near) == 2 and near[0][0] != near[1][0] else 0.0)
        if slope * direction > 0:
            (x0, p0), (x1, p1) = near
            x = x0 + (target - p0) * (x1 - x0) / (p1 - p0)
        else:
            x0, p0 = near[0]
            if phi_floor is not None:
                x = x0 * (target - phi_floor) / (p0 - phi_floor) if p0 > phi_floor else 0.5 * x0
            else:
                grow = (target - p0) * direction > 0
                x = max(1.5 * x0, x0 + 0.1) if grow else 0.5 * x0
        x = min(max(x, x_now / 3.0), 3.0 * x_now) if x_now > 0 else x
    return min(max(x, lo), hi)


def search_knobs(evaluate, start: dict, knobs, bounds: dict, target_deg: float, tol_deg: float,
                 max_trials: int):
    """Move the contact micro-parameters ``knobs`` (in order) until ``evaluate`` gives an
    angle within ``tol_deg`` of ``target_deg``.

    ``evaluate(params)`` shears with the micro-parameters ``params`` (every knob's
    current value) and returns a dict with at least ``phi_deg``. Each knob is searched
    with the others held (``_next_guess``); the next knob is searched only when this one
    cannot reach the target inside its ``bounds`` (it repeats a value already tried,
    usually a bound), from the value of its best trial. Stops when within tolerance or
    after ``max_trials`` evaluations. Deterministic: the same answers give the same trials.

    Returns ``(trials, best, converged)``: ``trials`` is a list of dicts
    ``{"params": {...}, **evaluate's record}`` in order, ``best`` the index of the trial
    closest to the target."""
    knobs = tuple(knobs)
    params = {k: float(v) for k, v in start.items()}
    trials, done = [], {}

    def trial(p):
        key = tuple((k, round(v, 6)) for k, v in sorted(p.items()))
        if key in done:  # already sheared with these micro-parameters
            return trials[done[key]]["phi_deg"]
        rec = evaluate(dict(p))
        done[key] = len(trials)
        trials.append({"params": dict(p), **rec})
        log.info("calibration trial %d: %s -> phi %.2f deg", len(trials),
                 ", ".join(f"{k} {v:.4g}" for k, v in p.items()), rec["phi_deg"])
        return rec["phi_deg"]

    converged = False
    for knob in knobs:
        lo, hi = bounds[knob]
        x = min(max(params[knob], lo), hi)
        pts = []
        while len(trials) < max_trials:
            params[knob] = x
            phi = trial(params)
            pts.append((x, phi))
            if abs(phi - target_deg) <= tol_deg:
                converged = True
                break
            nxt = _next_guess(pts, target_deg, x, lo, hi, KNOB_ANCHOR.get(knob),
                              KNOB_DIRECTION[knob])
            if any(abs(nxt - p[0]) < 1e-4 for p in pts):
                break  # a value already tried (a bound): this knob cannot reach the target
            x = nxt
        if converged or len(trials) >= max_trials:
            break
        params[knob] = min(pts, key=lambda p: abs(p[1] - target_deg))[0]
    best = int(np.argmin([abs(t["phi_deg"] - target_deg) for t in trials]))
    return trials, best, converged


def _shear_pool(workers: int, n_tests: int):
    """A pool of ``min(workers, n_tests)`` fresh processes (spawned: an OpenMP runtime
    does not survive a fork) with one engine thread each; None for one worker."""
    n = min(int(workers), int(n_tests))
    if n <= 1:
        return None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    return ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_one_engine_thread)


def _one_engine_thread():
    import numba
    numba.set_num_threads(1)


def _shear_task(task):
    return run_shear_test(*task)


def calibrate(cfg: SceneConfig, sc: ShearConfig, target_deg: float = LAB_FRICTION_ANGLE_DEG,
              tol_deg: float = 1.0, max_trials: int = 6, sample=None, mu_bounds=(0.02, 2.0),
              mu_r_bounds=(0.0, 2.0), knobs=("friction", "rolling_friction"),
              stiffness_ratio_bounds=(1.0, 4.0), workers: int = 1):
    """Find contact micro-parameters (``knobs``, in search order: by default friction,
    then if needed rolling resistance) giving the direct-shear angle ``target_deg``.

    Each trial shears the same sample at every normal stress and fits Mohr-Coulomb to the
    peaks. Each knob is searched by secant steps (friction anchored at the angle of a
    frictionless packing), then regula falsi once the target is bracketed; the next knob
    is searched only if the target lies outside the previous one's bounds
    (``search_knobs``). Stops when the fitted angle is within ``tol_deg`` of the target
    or after ``max_trials`` trials (each = one test per stress). The search starts from
    the contact section's values. ``workers`` > 1 shears a trial's normal stresses side by
    side in that many processes of one engine thread each (the tests are independent, so
    the records are those of one process).

    Returns a dict: ``trials`` (list of dicts params, mu, mu_r, stiffness_ratio, phi_deg,
    c_pa, r2, tests), ``params`` (the best trial's micro-parameters), ``friction``,
    ``rolling_friction``, ``stiffness_ratio`` (the same), ``converged``, ``target_deg``,
    ``tol_deg``, ``knobs``, ``best`` (index of the best trial), ``geom``.
    """
    if not (isinstance(tol_deg, (int, float)) and tol_deg > 0):
        raise ConfigError("tol_deg", tol_deg, "a tolerance > 0 deg")
    if not (isinstance(target_deg, (int, float)) and 0 < target_deg < 90):
        raise ConfigError("target_deg", target_deg, "an angle in (0, 90) deg")
    if not (isinstance(max_trials, int) and max_trials >= 1):
        raise ConfigError("max_trials", max_trials, "an integer >= 1")
    for k in knobs:
        if k not in KNOB_DIRECTION:
            raise ConfigError("knobs", k, f"one of {sorted(KNOB_DIRECTION)}")
    sim, geom = make_sample(cfg, sc) if sample is None else sample
    c0 = cfg.contact

    pool = _shear_pool(workers, len(sc.normal_stresses))

    def evaluate(params):
        # Between trials too: with worker processes the tests themselves poll elsewhere.
        interrupt.check("before a new trial")
        c2 = _with_params(cfg, params)
        if pool is None:
            tests = [run_shear_test(sim, geom, c2, sc, s) for s in sc.normal_stresses]
        else:  # each stress's test is independent of the others: the same records, side by side
            tests = list(pool.map(_shear_task, [(sim, geom, c2, sc, s) for s in sc.normal_stresses]))
        phi, c, r2 = mohr_coulomb([t["sigma_n"] for t in tests], [t["peak"] for t in tests])
        log.info("  c %.2f kPa, R^2 %.4f", c / 1e3, r2)
        return {"mu": params["friction"], "mu_r": params["rolling_friction"],
                "stiffness_ratio": params["stiffness_ratio"], "phi_deg": phi, "c_pa": c, "r2": r2,
                "tests": tests}

    start = {"friction": c0.friction, "rolling_friction": c0.rolling_friction,
             "stiffness_ratio": c0.stiffness_ratio}
    bounds = {"friction": tuple(mu_bounds), "rolling_friction": tuple(mu_r_bounds),
              "stiffness_ratio": tuple(stiffness_ratio_bounds)}
    try:
        trials, best, converged = search_knobs(evaluate, start, knobs, bounds, target_deg, tol_deg, max_trials)
    finally:
        if pool is not None:
            pool.shutdown()
    b = trials[best]
    log.info("calibration %s after %d trials: mu %.4f, mu_r %.4f, kn/ks %.4g, phi %.2f deg "
             "(target %.2f +- %.2f)", "converged" if converged else "NOT converged", len(trials),
             b["mu"], b["mu_r"], b["stiffness_ratio"], b["phi_deg"], target_deg, tol_deg)
    return {"trials": trials, "params": dict(b["params"]), "friction": b["mu"],
            "rolling_friction": b["mu_r"], "stiffness_ratio": b["stiffness_ratio"],
            "converged": converged, "target_deg": float(target_deg), "tol_deg": float(tol_deg),
            "knobs": tuple(knobs), "best": best, "geom": geom}



def run_calibration(cfg: SceneConfig, sc: ShearConfig, cal: CalibrationConfig, sample=None, workers: int = 1):
    """Shear one sample with trial micro-parameters until the target angle is reached
    (``calibrate``); returns its result dict plus ``wall_seconds``."""
    t0 = time.perf_counter()
    if sample is None:
        sample = make_sample(cfg, sc)
    res = calibrate(cfg, sc, target_deg=cal.target_deg, tol_deg=cal.tol_deg, max_trials=cal.max_trials,
                    sample=sample, mu_bounds=cal.friction_bounds, mu_r_bounds=cal.rolling_friction_bounds,
                    knobs=cal.knobs, stiffness_ratio_bounds=cal.stiffness_ratio_bounds, workers=workers)
    res["wall_seconds"] = time.perf_counter() - t0
    res["sample_fingerprint"] = sample_fingerprint(sample[0]) if sample[0] is not None else ""
    return res


def contact_source(raw: dict) -> str:
    """``contact.source`` of a raw config (validated; default ``calibrated``)."""
    return ContactModel(**{k: v for k, v in (raw.get("contact") or {}).items() if k == "source"}).source


def calibrated_layers(cfg: SceneConfig) -> list:
    """Indices of the ground layers that get a direct-shear calibration of their own: those
    with their own contact parameters (``particles.layers[k].contact``) whose source
    (default ``contact.source``) is ``calibrated``. Layers without their own contact use
    the contact section, calibrated once (``run_calibration`` on the section's grains)."""
    return [k for k, layer in enumerate(cfg.particles.layers)
            if layer.contact and layer.contact.get("source", cfg.contact.source) == "calibrated"]


def layer_target_deg(raw: dict, k: int) -> float:
    """The friction angle (deg) layer ``k``'s own calibration aims at: the layer's
    ``calibration_target_deg``, else ``calibration.target_deg``."""
    own = SceneConfig.from_dict(raw).particles.layers[k].calibration_target_deg
    if own is not None:
        return float(own)
    return float(CalibrationConfig.from_dict(raw.get("calibration")).target_deg)


def layer_scene(cfg: SceneConfig, k: int) -> SceneConfig:
    """The calibration scene of ground layer ``k``: a uniform ground of the layer's radii
    and density whose contact section is the layer's material (the section's keys
    overridden by the layer's), so the search starts from the layer's values."""
    if not 0 <= k < len(cfg.particles.layers):
        raise ConfigError("--layer", k, f"a layer index in [0, {len(cfg.particles.layers)}) (particles.layers)")
    layer = cfg.particles.layers[k]
    pc = dataclasses.replace(cfg.particles, r_min=layer.r_min, r_max=layer.r_max, density=layer.density, layers=())
    return dataclasses.replace(cfg, particles=pc, contact=dataclasses.replace(cfg.contact, **layer.contact))


def effective_config(raw: dict, calibration_path=None, layer_calibrations=()) -> tuple[dict, dict]:
    """``_section_config`` (the contact section, as today), then each layer of
    ``calibrated_layers`` takes its own calibration from ``layer_calibrations`` (artefacts
    of ``leakdem calibrate --layer k``, one per such layer, each made from this layer's
    grains and start values): its chosen micro-parameters replace the layer's contact
    keys. The record gains ``layers`` (``_with_layers``)."""
    out, record = _section_config(raw, calibration_path)
    sc = SceneConfig.from_dict(out)
    want = calibrated_layers(sc)
    given = {}
    for path in layer_calibrations or ():
        cal = read_calibration(path)
        k = cal["layer"]
        if k not in want or k in given:
            raise ConfigError("--layer-calibration", str(path),
                              f"one calibration per ground layer whose own contact source is calibrated (layers {want}); "
                              f"this one is of layer {k}" + (", given twice" if k in given else ""))
        ref = layer_scene(SceneConfig.from_dict(cal["config"]), k)
        mine = layer_scene(SceneConfig.from_dict(raw), k)
        a, b = dataclasses.asdict(mine.contact), dataclasses.asdict(ref.contact)
        differ = [f"contact.{f}" for f in a if f not in (*cal["knobs"], "source") and a[f] != b[f]]
        differ += [f"particles.layers[{k}].{f}" for f in ("r_min", "r_max", "density", "particle_scale")
                   if getattr(mine.particles, f) != getattr(ref.particles, f)]
        target = layer_target_deg(raw, k)
        if not math.isclose(float(cal["target_deg"]), target, rel_tol=0.0, abs_tol=1e-9):
            differ.append(f"the target angle ({cal['target_deg']:g} deg, not {target:g})")
        if differ:
            raise ConfigError("--layer-calibration", str(path),
                              f"a calibration made from layer {k}'s grains and contact (it differs in {', '.join(differ)})")
        given[k] = (str(path), cal)
    missing = [k for k in want if k not in given]
    if missing:
        raise ConfigError(f"particles.layers[{missing[0]}].contact.source", "calibrated",
                          f"a calibration artefact of layer {missing[0]} given with --layer-calibration (from "
                          f"`leakdem calibrate --layer {missing[0]}`); or source: table2 to use the layer's contact as written")
    if given:
        out = copy.deepcopy(out)
        for k, (path, cal) in given.items():
            layer = out["particles"]["layers"][k]
            layer["contact"] = {**layer["contact"], **{f: cal["chosen"][f] for f in CALIBRATION_KNOBS}}
            if not cal["converged"]:
                log.warning("layer %d's calibration %s did not converge: its best trial (phi %.2f deg) is used",
                            k, path, cal["chosen"]["phi_deg"])
    return out, _with_layers(out, record, given)


def _section_config(raw: dict, calibration_path=None) -> tuple[dict, dict]:
    """The config a bed or case runs with, and a record of where its contact came from.

    ``contact.source: table2``: ``raw`` unchanged (no calibration may be given).
    ``calibrated``: a copy of ``raw`` whose contact friction, rolling_friction and
    stiffness_ratio are the calibration artefact's chosen values; the artefact must have
    been made from this contact section (every key it did not move equal). Returns
    ``(config, record)``; ``record`` (JSON-able) names the source and, when calibrated, the
    artefact, the chosen micro-parameters, the angle reached and whether it converged."""
    source = contact_source(raw)
    if source == "table2":
        if calibration_path is not None:
            raise ConfigError("--calibration", str(calibration_path),
                              "no calibration artefact with contact.source: table2 (the contact section is "
                              "used as written); set contact.source: calibrated to use one")
        c = ContactModel(**(raw.get("contact") or {}))
        return raw, {"source": "table2", **{k: float(getattr(c, k)) for k in CALIBRATION_KNOBS}}
    if calibration_path is None:
        raise ConfigError("contact.source", source,
                          "a calibration artefact given with --calibration (from `leakdem calibrate`) when "
                          "contact.source is calibrated; or contact.source: table2 to use the contact "
                          "section as written")
    cal = read_calibration(calibration_path)
    mine = dataclasses.asdict(ContactModel(**(raw.get("contact") or {})))
    theirs = dataclasses.asdict(ContactModel(**(cal["config"].get("contact") or {})))
    differ = [k for k in mine if k not in (*cal["knobs"], "source") and mine[k] != theirs[k]]
    if differ:
        raise ConfigError("--calibration", str(calibration_path),
                          "a calibration made from this contact section (it differs in "
                          + ", ".join(f"contact.{k}: {theirs[k]!r} there, {mine[k]!r} here" for k in differ) + ")")
    scale = float((raw.get("particles") or {}).get("particle_scale", 1.0))
    if not math.isclose(scale, cal["particle_scale"], rel_tol=1e-12):
        log.warning("calibration %s was made at particle_scale %g, this run is at %g: the micro-parameters "
                    "are used as they are (the shear box is sized in mean diameters)", calibration_path,
                    cal["particle_scale"], scale)
    out = copy.deepcopy(raw)
    out["contact"] = {**(raw.get("contact") or {}), **{k: cal["chosen"][k] for k in CALIBRATION_KNOBS}}
    record = {"source": "calibrated", "calibration": str(calibration_path),
              "calibration_git_revision": cal["git_revision"],
              **{k: cal["chosen"][k] for k in CALIBRATION_KNOBS},
              "phi_deg": cal["chosen"]["phi_deg"], "target_deg": cal["target_deg"], "tol_deg": cal["tol_deg"],
              "converged": cal["converged"], "n_trials": cal["n_trials"]}
    if not cal["converged"]:
        log.warning("calibration %s did not converge: its best trial (phi %.2f deg against %.2f +- %.2f) is used",
                    calibration_path, cal["chosen"]["phi_deg"], cal["target_deg"], cal["tol_deg"])
    return out, record


def _with_layers(cfg: dict, record: dict, given: dict) -> dict:
    """``record`` plus, for a ground whose layers carry their own contact parameters, each
    layer's material as used (``layers``: name, whether it has its own contact, source,
    the knobs and the rest of the model, and for a layer calibrated on its own its
    calibration: path, angle, target, converged, every trial)."""
    sc = SceneConfig.from_dict(cfg)
    if not per_layer_contact(sc):
        return record
    mats = scene_materials(sc)
    rows = []
    for k, (layer, m) in enumerate(zip(sc.particles.layers, mats.models)):
        row = {"name": layer.name, "own_contact": bool(layer.contact),
               "source": m.source if layer.contact else record["source"],
               **{f: float(getattr(m, f)) for f in (*CALIBRATION_KNOBS, "e_star", "normal_damping",
                                                     "shear_damping", "poisson_ratio")}}
        if k in given:
            path, cal = given[k]
            row["calibration"] = {"path": path, "git_revision": cal["git_revision"], "phi_deg": cal["chosen"]["phi_deg"],
                                  "target_deg": cal["target_deg"], "tol_deg": cal["tol_deg"],
                                  "converged": cal["converged"], "n_trials": cal["n_trials"],
                                  "trials": [{f: t[f] for f in (*CALIBRATION_KNOBS, "phi_deg")} for t in cal["trials"]]}
        rows.append(row)
    return {**record, "layers": rows, "mixing": mats.mixing}


__all__ = ["KIND", "CALIBRATION_KNOBS", "run_calibration", "write_calibration", "read_calibration", "effective_config",
           "contact_source", "calibrate", "search_knobs", "calibrated_layers", "layer_scene"]
