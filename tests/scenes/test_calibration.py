"""The calibration search, its artefact, and how it replaces the contact section
(no DEM: the angle laws are synthetic)."""
from __future__ import annotations

import dataclasses
import json
import math

import h5py
import numpy as np
import pytest

from leakdem.artefacts.calibration import read_calibration, write_calibration
from leakdem.config import CalibrationConfig, RunConfig, SceneConfig, ShearConfig
from leakdem.errors import ConfigError
from leakdem.scenes import calibration as calmod
from leakdem.scenes.calibration import effective_config, search_knobs

START = {"friction": 0.3, "rolling_friction": 0.3, "stiffness_ratio": 2.0}
BOUNDS = {"friction": (0.02, 2.0), "rolling_friction": (0.0, 2.0), "stiffness_ratio": (1.0, 4.0)}


def _law(p):
    """A made-up strength law: stronger with friction and rolling resistance, weaker with kn/ks."""
    return math.degrees(math.atan(0.1 + 0.6 * math.tanh(2 * p["friction"]) + 0.2 * p["rolling_friction"]
                                  + 0.15 * (2.0 - p["stiffness_ratio"])))


def _evaluate(calls):
    def ev(p):
        calls.append(dict(p))
        return {"phi_deg": _law(p)}
    return ev


def test_friction_alone_reaches_the_papers_angle():
    calls = []
    trials, best, ok = search_knobs(_evaluate(calls), START, ("friction", "rolling_friction"), BOUNDS,
                                    30.65, 0.2, 8)
    assert ok and abs(trials[best]["phi_deg"] - 30.65) <= 0.2
    assert trials[0]["params"] == START  # starts from the contact section
    assert {c["rolling_friction"] for c in calls} == {0.3} and {c["stiffness_ratio"] for c in calls} == {2.0}


def test_stiffness_ratio_is_searched_when_friction_cannot_reach():
    # Friction held at >= 0.25 cannot bring the angle below ~23.6 deg; kn/ks (a decreasing law) can.
    bounds = {**BOUNDS, "friction": (0.25, 2.0)}
    calls = []
    trials, best, ok = search_knobs(_evaluate(calls), START, ("friction", "stiffness_ratio"), bounds,
                                    21.0, 0.2, 12)
    assert ok, [(t["params"], t["phi_deg"]) for t in trials]
    chosen = trials[best]["params"]
    assert chosen["friction"] == 0.25 and chosen["stiffness_ratio"] > 2.0
    assert {c["rolling_friction"] for c in calls} == {0.3}
    # Deterministic: the same answers give the same trials.
    again, best2, _ = search_knobs(_evaluate([]), START, ("friction", "stiffness_ratio"), bounds, 21.0, 0.2, 12)
    assert [t["params"] for t in again] == [t["params"] for t in trials] and best2 == best


@pytest.mark.parametrize("target", [22.0, 28.0])
def test_stiffness_ratio_alone_in_both_directions(target):
    trials, best, ok = search_knobs(_evaluate([]), START, ("stiffness_ratio",), BOUNDS, target, 0.2, 10)
    assert ok and abs(trials[best]["phi_deg"] - target) <= 0.2, [(t["params"], t["phi_deg"]) for t in trials]
    assert (trials[best]["params"]["stiffness_ratio"] > 2.0) == (target < _law(START))


def test_max_trials_stops_and_keeps_the_best():
    trials, best, ok = search_knobs(_evaluate([]), START, ("friction",), BOUNDS, 30.65, 1e-6, 2)
    assert not ok and len(trials) == 2
    assert best == int(np.argmin([abs(t["phi_deg"] - 30.65) for t in trials]))


def test_calibrate_moves_only_its_knobs(monkeypatch):
    def fake_test(sim, geom, cfg, sc, sigma_n, velocity=None, progress=None):
        c = cfg.contact
        tan = math.tan(math.radians(_law({"friction": c.friction, "rolling_friction": c.rolling_friction,
                                          "stiffness_ratio": c.stiffness_ratio})))
        return {"sigma_n": sigma_n, "peak": 1e3 + sigma_n * tan, "residual": 0.8 * sigma_n * tan,
                "wall_seconds": 0.1}
    monkeypatch.setattr(calmod, "run_shear_test", fake_test)
    cal = CalibrationConfig(knobs=("stiffness_ratio",), tol_deg=0.3, max_trials=10)
    res = calmod.run_calibration(SceneConfig(), ShearConfig(), cal, sample=(None, {}))
    assert res["converged"] and res["friction"] == 0.3 and res["rolling_friction"] == 0.3
    assert res["stiffness_ratio"] != 2.0 and res["knobs"] == ("stiffness_ratio",)


def _result(trials, converged=True):
    recs = [{"params": dict(zip(("friction", "rolling_friction", "stiffness_ratio"), t[:3])), "phi_deg": t[3],
             "c_pa": 2e3, "r2": 0.99, "tests": [{"sigma_n": s, "peak": s * 0.6, "residual": s * 0.5,
                                                  "wall_seconds": 2.0} for s in (5e4, 1e5)]} for t in trials]
    best = int(np.argmin([abs(r["phi_deg"] - 30.65) for r in recs]))
    return {"trials": recs, "best": best, "converged": converged, "target_deg": 30.65, "tol_deg": 1.0,
            "knobs": ("friction", "rolling_friction"), "wall_seconds": 4.0, "sample_fingerprint": "ab"}


@pytest.fixture
def artefact(tmp_path):
    raw = {"contact": {"e_star": 5e7}, "particles": {"particle_scale": 3.0}}
    cfg = SceneConfig.from_dict(raw)
    sc = ShearConfig(normal_stresses=(5e4, 1e5))
    path = tmp_path / "calibration.h5"
    write_calibration(path, _result([(0.3, 0.3, 2.0, 35.46), (0.19, 0.3, 2.0, 30.9)]), cfg, sc,
                      CalibrationConfig(), raw_config=raw)
    return path, raw


def test_artefact_holds_every_trial_with_units(artefact):
    path, _ = artefact
    with h5py.File(path) as f:
        assert f.attrs["kind"] == "leakdem-calibration" and f.attrs["converged"]
        assert f.attrs["target_deg"] == 30.65 and f.attrs["tol_deg"] == 1.0
        for k in ("config_json", "git_revision", "leakdem_version", "versions"):
            assert k in f.attrs
        names = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        assert {"trials/friction", "trials/phi_deg", "trials/peaks", "trials/normal_stresses", "trials/r2",
                "trials/c_pa", "trials/stiffness_ratio", "trials/rolling_friction"} <= set(names)
        for n in names:
            assert f[n].attrs["units"], n
        assert f["trials/peaks"].shape == (2, 2)
    cal = read_calibration(path)
    assert cal["chosen"]["friction"] == 0.19 and cal["chosen"]["phi_deg"] == 30.9
    assert [t["phi_deg"] for t in cal["trials"]] == [35.46, 30.9] and cal["n_trials"] == 2
    assert cal["knobs"] == ("friction", "rolling_friction")


def test_calibrated_source_takes_the_chosen_micro_parameters(artefact):
    path, raw = artefact
    eff, rec = effective_config(raw, path)
    assert eff["contact"]["friction"] == 0.19 and eff["contact"]["rolling_friction"] == 0.3
    assert eff["contact"]["stiffness_ratio"] == 2.0 and eff["contact"]["e_star"] == 5e7
    assert raw["contact"] == {"e_star": 5e7}  # the input is not modified
    assert rec["source"] == "calibrated" and rec["friction"] == 0.19 and rec["converged"]
    assert RunConfig.from_dict(eff).scene.contact.friction == 0.19
    json.dumps(rec)


def test_calibrated_source_needs_the_artefact_and_table2_refuses_it(artefact):
    path, raw = artefact
    with pytest.raises(ConfigError, match="contact.source.*--calibration"):
        effective_config(raw, None)
    t2 = {**raw, "contact": {"e_star": 5e7, "source": "table2", "friction": 0.3}}
    eff, rec = effective_config(t2, None)
    assert eff is t2 and rec == {"source": "table2", "friction": 0.3, "rolling_friction": 0.3, "stiffness_ratio": 2.0}
    with pytest.raises(ConfigError, match="--calibration.*table2"):
        effective_config(t2, path)


def test_a_calibration_of_another_contact_is_refused(artefact):
    path, raw = artefact
    with pytest.raises(ConfigError, match="contact.e_star"):
        effective_config({**raw, "contact": {"e_star": 1e8}}, path)
    # A knob it moved may differ (that is what it replaces); one it held may not.
    effective_config({**raw, "contact": {"e_star": 5e7, "friction": 0.5}}, path)
    with pytest.raises(ConfigError, match="contact.stiffness_ratio"):
        effective_config({**raw, "contact": {"e_star": 5e7, "stiffness_ratio": 3.0}}, path)


@pytest.mark.parametrize("data,key", [
    ({"knobs": ["friction", "mu"]}, "calibration.knobs"),
    ({"knobs": "friction"}, "calibration.knobs"),
    ({"knobs": []}, "calibration.knobs"),
    ({"target_deg": 0.0}, "calibration.target_deg"),
    ({"tol_deg": -1.0}, "calibration.tol_deg"),
    ({"max_trials": 0}, "calibration.max_trials"),
    ({"friction_bounds": [0.5, 0.1]}, "calibration.friction_bounds"),
    ({"stiffness_ratio_bounds": [0.0, 3.0]}, "calibration.stiffness_ratio_bounds"),
    ({"target": 30.0}, "calibration.target"),
])
def test_bad_calibration_settings_are_refused_by_name(data, key):
    with pytest.raises(ConfigError) as exc:
        RunConfig.from_dict({"calibration": data})
    assert key in str(exc.value)


def test_contact_source_is_validated():
    with pytest.raises(ConfigError, match="contact.source.*calibrated.*table2"):
        SceneConfig.from_dict({"contact": {"source": "paper"}})
    assert dataclasses.asdict(SceneConfig().contact)["source"] == "calibrated"


@pytest.mark.slow
def test_side_by_side_stresses_give_the_serial_calibration():
    """Each normal stress's test is independent: sheared two at a time in spawned
    processes, a trial records exactly what one process records (reduced box, one trial)."""
    from leakdem.scenes.shear import make_sample
    raw = {"shear": {"length_diameters": 16.0, "height_diameters": 8.0, "normal_stresses": [100e3, 200e3],
                     "max_displacement": 0.04, "rate_check": False}, "dem": {"threads": 1}}
    cfg = SceneConfig.from_dict(raw)
    sc = ShearConfig.from_dict(raw["shear"])
    cal = CalibrationConfig(max_trials=1)
    sample = make_sample(cfg, sc)
    serial = calmod.run_calibration(cfg, sc, cal, sample=sample, workers=1)
    paired = calmod.run_calibration(cfg, sc, cal, sample=sample, workers=2)
    a, b = serial["trials"][0], paired["trials"][0]
    assert a["phi_deg"] == b["phi_deg"] and a["c_pa"] == b["c_pa"]
    for ta, tb in zip(a["tests"], b["tests"]):
        assert ta["sigma_n"] == tb["sigma_n"] and ta["peak"] == tb["peak"]
        np.testing.assert_array_equal(ta["tau"], tb["tau"])
