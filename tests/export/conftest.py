"""A tiny bed and two short cases (with and without water), built once for the export tests.

The scene is the one of tests/scenes/test_case.py (its SMALL config), with a shorter
leakage stage: the export only needs the artefacts' layout, not a developed pit."""
import importlib.util
from pathlib import Path

import pytest

from leakdem.config import RunConfig
from leakdem.scenes.bed import generate_bed, write_bed
from leakdem.scenes.case import run_case


def _small_config():
    path = Path(__file__).resolve().parents[1] / "scenes" / "test_case.py"
    spec = importlib.util.spec_from_file_location("_scenes_test_case", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    cfg = {k: (dict(v) if isinstance(v, dict) else v) for k, v in mod.SMALL.items()}
    cfg["leakage"] = {**cfg["leakage"], "duration": 0.06, "checkpoint_interval": 0.06}
    return cfg


@pytest.fixture(scope="session")
def artefacts(tmp_path_factory):
    """(config dict, bed path, wet case path, dry case path)."""
    d = tmp_path_factory.mktemp("export")
    cfg = _small_config()
    run = RunConfig.from_dict(cfg)
    sim, report = generate_bed(run.scene)
    bed = d / "bed.h5"
    write_bed(bed, sim, run.scene, report, raw_config=cfg)
    wet, dry = d / "W0.3_gwl1.2_r0.h5", d / "dry.h5"
    run_case(run, "wet", bed, wet, progress=False)
    run_case(run, "dry", bed, dry, progress=False)
    return cfg, bed, wet, dry
