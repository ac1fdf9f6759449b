"""The calibration artefact's layout (kind ``leakdem-calibration``): writer and reader.

Attributes: target, tolerance, knobs, converged, best trial, the search's start, the
sample's fingerprint. ``chosen``: the micro-parameters the bed and cases use, with the
angle reached. ``trials``: one row per trial (micro-parameters, phi, cohesion, R^2, peaks
and residuals per normal stress, wall time).
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..config import CALIBRATION_KNOBS
from ..io import atomic_h5, provenance, write_dataset
from . import CALIBRATION, open_artefact

__all__ = ["TRIAL_DATASETS", "write_calibration", "read_calibration"]

TRIAL_DATASETS = (("friction", "-", "sliding friction coefficient mu of each trial"),
                  ("rolling_friction", "-", "rolling resistance coefficient mu_r of each trial"),
                  ("stiffness_ratio", "-", "kn / ks of each trial"),
                  ("phi_deg", "deg", "Mohr-Coulomb peak friction angle of each trial"),
                  ("c_pa", "Pa", "Mohr-Coulomb cohesion of each trial"),
                  ("r2", "-", "R^2 of each trial's Mohr-Coulomb fit"))


def write_calibration(path, res: dict, cfg, sc, cal, raw_config: dict | None = None, layer=(-1, "")):
    """The calibration artefact (kind ``leakdem-calibration``) of the search result ``res``
    (``scenes.calibration.run_calibration``); ``cfg``, ``sc``, ``cal``: the scene, shear and
    calibration sections; ``layer``: (index, name) of the ground layer it calibrates
    (``calibrate --layer``; -1: the contact section). Units on every dataset."""
    trials = res["trials"]
    sig = np.array(sc.normal_stresses, float)
    best = trials[res["best"]]
    conf = raw_config if raw_config is not None else {**cfg.to_dict(), "shear": dataclasses.asdict(sc),
                                                      "calibration": dataclasses.asdict(cal)}
    with atomic_h5(path) as f:
        f.attrs["kind"] = CALIBRATION
        for k, v in provenance(conf, cfg.bed.seed).items():
            f.attrs[k] = v
        f.attrs["particle_scale"] = cfg.particles.particle_scale
        f.attrs["layer"], f.attrs["layer_name"] = int(layer[0]), str(layer[1])
        f.attrs["target_deg"] = float(res["target_deg"])
        f.attrs["tol_deg"] = float(res["tol_deg"])
        f.attrs["knobs_json"] = json.dumps(list(res["knobs"]))
        f.attrs["converged"] = bool(res["converged"])
        f.attrs["n_trials"] = len(trials)
        f.attrs["best"] = int(res["best"])
        f.attrs["wall_seconds"] = float(res.get("wall_seconds", float("nan")))
        f.attrs["sample_fingerprint"] = res.get("sample_fingerprint", "")
        f.attrs["start_json"] = json.dumps({k: float(getattr(cfg.contact, k)) for k in CALIBRATION_KNOBS})
        ch = f.create_group("chosen")
        for k in CALIBRATION_KNOBS:
            ch.attrs[k] = float(best["params"][k])
        ch.attrs["phi_deg"] = float(best["phi_deg"])
        ch.attrs["c_pa"] = float(best["c_pa"])
        ch.attrs["r2"] = float(best["r2"])
        ch.attrs["units_json"] = json.dumps({"friction": "-", "rolling_friction": "-", "stiffness_ratio": "-",
                                             "phi_deg": "deg", "c_pa": "Pa", "r2": "-"})
        g = f.create_group("trials")
        for name, units, desc in TRIAL_DATASETS:
            col = [t["params"][name] for t in trials] if name in CALIBRATION_KNOBS else [t[name] for t in trials]
            write_dataset(g, name, np.array(col, float), units, desc)
        write_dataset(g, "normal_stresses", sig, "Pa", "normal stresses: the columns of peaks and residuals")
        write_dataset(g, "peaks", np.array([[x["peak"] for x in t["tests"]] for t in trials], float), "Pa",
                      "peak shear stress of every trial (rows) at every normal stress (columns)")
        if all("residual" in x for t in trials for x in t["tests"]):
            write_dataset(g, "residuals", np.array([[x["residual"] for x in t["tests"]] for t in trials], float),
                          "Pa", "residual shear stress (mean of the last 20 % of the displacement)")
        if all("wall_seconds" in x for t in trials for x in t["tests"]):
            write_dataset(g, "wall_seconds", np.array([sum(x["wall_seconds"] for x in t["tests"]) for t in trials],
                                                      float), "s", "wall time of each trial (all stresses)")


def _attr(v):
    return v.item() if hasattr(v, "item") else v


def read_calibration(path) -> dict:
    """The calibration artefact as a plain dict: ``target_deg``, ``tol_deg``, ``knobs``,
    ``converged``, ``best``, ``chosen`` (micro-parameters, phi_deg, c_pa, r2),
    ``trials`` (list of dicts: friction, rolling_friction, stiffness_ratio, phi_deg, c_pa,
    r2, peaks), ``normal_stresses``, ``config`` (the config it was made with), ``path``,
    ``git_revision``, ``wall_seconds``, ``particle_scale``."""
    with open_artefact(path, CALIBRATION) as f:
        a = {k: _attr(v) for k, v in f.attrs.items()}
        chosen = {k: float(_attr(f["chosen"].attrs[k])) for k in (*CALIBRATION_KNOBS, "phi_deg", "c_pa", "r2")}
        g = f["trials"]
        cols = {name: g[name][()] for name, _, _ in TRIAL_DATASETS}
        peaks = g["peaks"][()]
        sig = g["normal_stresses"][()]
    n = int(a["n_trials"])
    trials = [{**{name: float(cols[name][i]) for name in cols}, "peaks": peaks[i].tolist()} for i in range(n)]
    return {"path": str(path), "target_deg": float(a["target_deg"]), "tol_deg": float(a["tol_deg"]),
            "knobs": tuple(json.loads(a["knobs_json"])), "converged": bool(a["converged"]),
            "best": int(a["best"]), "n_trials": n, "chosen": chosen, "trials": trials,
            "normal_stresses": sig.tolist(), "config": json.loads(a["config_json"]),
            "git_revision": a.get("git_revision", "unknown"), "wall_seconds": float(a.get("wall_seconds", np.nan)),
            "particle_scale": float(a["particle_scale"]), "start": json.loads(a["start_json"]),
            "layer": int(a.get("layer", -1))}
