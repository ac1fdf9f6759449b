"""`leakdem shear --calibrate` aims at the config's calibration.target_deg, as `leakdem
calibrate` does, unless --target-deg is given. Arguments are parsed and the profile is
loaded; no shear test runs."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from leakdem.cli import build_parser
from leakdem.cli.shear import calibration_target
from leakdem.config import CalibrationConfig, load_profile

REPO = Path(__file__).resolve().parents[1]


def _args(*argv):
    return build_parser().parse_args(["shear", "--calibrate", "--out", "x.h5", *map(str, argv)])


def test_target_defaults_to_the_default_profiles_value():
    args = _args("--config", REPO / "config" / "config.yaml")
    assert args.target_deg is None  # not a number of its own: the profile decides
    _, run = load_profile(args.config)
    assert calibration_target(args, run.calibration) == pytest.approx(30.65)


def test_target_follows_the_profile(tmp_path):
    conf = tmp_path / "steeper.yaml"
    conf.write_text(yaml.safe_dump({"profile": "steeper", "calibration": {"target_deg": 33.5}}))
    args = _args("--config", conf)
    _, run = load_profile(args.config)
    assert calibration_target(args, run.calibration) == pytest.approx(33.5)


def test_target_without_a_config_is_the_schema_default():
    args = _args()
    _, run = load_profile(args.config)
    assert calibration_target(args, run.calibration) == pytest.approx(CalibrationConfig().target_deg)


def test_target_deg_given_wins(tmp_path):
    conf = tmp_path / "steeper.yaml"
    conf.write_text(yaml.safe_dump({"profile": "steeper", "calibration": {"target_deg": 33.5}}))
    args = _args("--config", conf, "--target-deg", 28.9)
    _, run = load_profile(args.config)
    assert calibration_target(args, run.calibration) == pytest.approx(28.9)


def test_calibrate_subcommand_uses_the_same_value():
    """The two commands agree: `leakdem calibrate` reads calibration.target_deg itself."""
    args = build_parser().parse_args(["calibrate", "--config", str(REPO / "config" / "config.yaml"), "--out", "x.h5"])
    _, run = load_profile(args.config)
    shear = _args("--config", REPO / "config" / "config.yaml")
    assert calibration_target(shear, run.calibration) == run.calibration.target_deg
