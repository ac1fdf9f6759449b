"""Per-layer calibration: a ground layer with its own contact and source calibrated is
calibrated on its own grains from its own start values; the bed and cases take its
artefact's chosen micro-parameters for that layer, and record them per layer."""
import copy
import json

import numpy as np
import pytest

from leakdem.artefacts.calibration import read_calibration, write_calibration
from leakdem.config import CalibrationConfig, RunConfig, SceneConfig, ShearConfig
from leakdem.errors import ConfigError
from leakdem.scenes.bed import scene_materials
from leakdem.scenes.calibration import calibrated_layers, effective_config, layer_scene

RAW = {"contact": {"source": "table2", "friction": 0.3},
       "particles": {"particle_scale": 3.0,
                     "layers": [{"name": "sand", "top": 2.5},
                                {"name": "fill", "r_min": 0.012, "r_max": 0.018, "density": 1900.0,
                                 "contact": {"friction": 0.5, "e_star": 2e7, "source": "calibrated"}}]}}


def _result(trials):
    recs = [{"params": dict(zip(("friction", "rolling_friction", "stiffness_ratio"), t[:3])), "phi_deg": t[3],
             "c_pa": 2e3, "r2": 0.99, "tests": [{"sigma_n": s, "peak": s * 0.6} for s in (5e4, 1e5)]} for t in trials]
    best = int(np.argmin([abs(r["phi_deg"] - 30.65) for r in recs]))
    return {"trials": recs, "best": best, "converged": True, "target_deg": 30.65, "tol_deg": 1.0,
            "knobs": ("friction", "rolling_friction"), "wall_seconds": 4.0, "sample_fingerprint": "ab"}


def _artefact(tmp_path, raw, k=1, name="layer1.h5"):
    cfg = layer_scene(SceneConfig.from_dict(raw), k)
    path = tmp_path / name
    write_calibration(path, _result([(0.5, 0.3, 2.0, 38.0), (0.27, 0.3, 2.0, 30.4)]), cfg,
                      ShearConfig(normal_stresses=(5e4, 1e5)), CalibrationConfig(), raw_config=raw,
                      layer=(k, cfg.particles.layers[k].name if cfg.particles.layers else "fill"))
    return path


def test_a_layer_is_calibrated_on_its_own_grains_from_its_own_values():
    cfg = SceneConfig.from_dict(RAW)
    assert calibrated_layers(cfg) == [1]
    ls = layer_scene(cfg, 1)
    assert ls.particles.layers == () and ls.particles.r_min == 0.012 and ls.particles.r_max == 0.018
    assert ls.particles.density == 1900.0 and ls.particles.particle_scale == 3.0
    assert ls.contact.friction == 0.5 and ls.contact.e_star == 2e7 and ls.contact.source == "calibrated"
    assert ls.contact.rolling_friction == cfg.contact.rolling_friction
    # the section's own calibration is not needed: its source is table2
    assert calibrated_layers(SceneConfig.from_dict({**RAW, "particles": {"layers": [
        {"top": 2.5}, {"contact": {"friction": 0.5, "source": "table2"}}]}})) == []


def test_the_layer_takes_its_calibration_and_records_it(tmp_path):
    path = _artefact(tmp_path, RAW)
    assert read_calibration(path)["layer"] == 1
    eff, rec = effective_config(copy.deepcopy(RAW), None, [path])
    assert eff["particles"]["layers"][1]["contact"]["friction"] == 0.27
    assert RAW["particles"]["layers"][1]["contact"]["friction"] == 0.5  # input untouched
    mats = scene_materials(RunConfig.from_dict(eff).scene)
    assert mats.models[1].friction == 0.27 and mats.models[1].e_star == 2e7
    assert mats.models[0].friction == 0.3
    rows = rec["layers"]
    assert [r["name"] for r in rows] == ["sand", "fill"] and rec["mixing"] == "lammps"
    assert rows[0]["source"] == "table2" and "calibration" not in rows[0]
    cal = rows[1]["calibration"]
    assert rows[1]["friction"] == 0.27 and cal["phi_deg"] == 30.4 and cal["converged"]
    assert [t["friction"] for t in cal["trials"]] == [0.5, 0.27]
    json.dumps(rec)


def test_a_calibrated_layer_needs_its_own_artefact_and_no_other(tmp_path):
    with pytest.raises(ConfigError, match=r"particles.layers\[1\].contact.source.*--layer-calibration"):
        effective_config(copy.deepcopy(RAW), None, [])
    path = _artefact(tmp_path, RAW)
    with pytest.raises(ConfigError, match="--layer-calibration.*given twice"):
        effective_config(copy.deepcopy(RAW), None, [path, path])
    other = copy.deepcopy(RAW)
    other["particles"]["layers"][1]["contact"]["e_star"] = 5e7  # another start material
    with pytest.raises(ConfigError, match="--layer-calibration.*contact.e_star"):
        effective_config(other, None, [path])
    coarser = copy.deepcopy(RAW)
    coarser["particles"]["layers"][1]["r_max"] = 0.02  # other grains
    with pytest.raises(ConfigError, match=r"--layer-calibration.*r_max"):
        effective_config(coarser, None, [path])
    table2 = copy.deepcopy(RAW)
    table2["particles"]["layers"][1]["contact"]["source"] = "table2"
    with pytest.raises(ConfigError, match="--layer-calibration.*layers \\[\\]"):
        effective_config(table2, None, [path])


def _with_target(raw, target, k=1):
    out = copy.deepcopy(raw)
    out["particles"]["layers"][k]["calibration_target_deg"] = target
    return out


@pytest.mark.parametrize("layer,allowed", [
    ({"calibration_target_deg": 95.0, "contact": {"friction": 0.5, "source": "calibrated"}}, "(0, 90)"),
    ({"calibration_target_deg": "36", "contact": {"friction": 0.5, "source": "calibrated"}}, "(0, 90)"),
    ({"calibration_target_deg": 36.0}, "calibrated on its own"),
    ({"calibration_target_deg": 36.0, "contact": {"friction": 0.5, "source": "table2"}}, "calibrated on its own"),
    # inherits contact.source = table2: nothing calibrates it
    ({"calibration_target_deg": 36.0, "contact": {"friction": 0.5}}, "calibrated on its own"),
])
def test_a_layers_calibration_target_is_refused_where_it_means_nothing(layer, allowed):
    raw = copy.deepcopy(RAW)
    raw["particles"]["layers"][1] = {"name": "fill", **layer}
    with pytest.raises(ConfigError) as exc:
        SceneConfig.from_dict(raw)
    assert "particles.layers[1].calibration_target_deg" in str(exc.value) and allowed in str(exc.value)


def test_a_layer_calibrates_to_its_own_target_and_a_stale_artefact_is_refused(tmp_path, monkeypatch):
    from leakdem.cli import shear as cli_shear
    from leakdem.scenes.calibration import layer_target_deg
    raw = _with_target(RAW, 36.0)
    assert layer_target_deg(raw, 1) == 36.0 and layer_target_deg(RAW, 1) == CalibrationConfig().target_deg
    # An artefact aimed at the section's 30.65 deg is not this layer's calibration any more.
    path = _artefact(tmp_path, RAW)
    with pytest.raises(ConfigError, match=r"--layer-calibration.*target angle \(30.65 deg, not 36\)"):
        effective_config(copy.deepcopy(raw), None, [path])
    # `leakdem calibrate --layer 1` searches towards the layer's target.
    seen = {}

    def fake_run(cfg, sc, cal, workers=1):
        seen["target"], seen["friction"] = cal.target_deg, cfg.contact.friction
        raise RuntimeError("stop before any simulation")

    monkeypatch.setattr(cli_shear, "run_calibration", fake_run)
    import yaml
    prof = tmp_path / "p.yaml"
    prof.write_text(yaml.safe_dump({**raw, "profile": "t"}))
    import argparse
    with pytest.raises(RuntimeError, match="stop before"):
        cli_shear.cmd_calibrate(argparse.Namespace(config=str(prof), layer=1, threads=1, out=str(tmp_path / "c.h5")))
    assert seen == {"target": 36.0, "friction": 0.5}
