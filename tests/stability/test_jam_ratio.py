"""The shipped profiles open their pipes at or above the measured jam ratio, so none of
them is warned that jamming will replace erosion."""
from pathlib import Path

import pytest
import yaml

from leakdem.config import RunConfig

PROFILES = sorted((Path(__file__).resolve().parents[2] / "config").glob("*.yaml"))


@pytest.mark.parametrize("path", PROFILES, ids=[p.name for p in PROFILES])
def test_profile_openings_clear_the_jam_ratio(path):
    run = RunConfig.from_dict(yaml.safe_load(path.read_text()))
    d = run.scene.particles.mean_diameter
    for name, case in run.cases.items():
        ratio = run.opening_width(case) / d
        print(f"{path.name} case {name}: W/d = {ratio:.2f} (jam_ratio {run.leakage.jam_ratio})")
        assert ratio >= run.leakage.jam_ratio, name
