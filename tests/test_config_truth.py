"""One source of config truth: every case's parameters (seepage model included) are built
when the profile loads; one loader serves every entry point; the schema's ranges and
names are the package's, and the manual's configuration table shows them."""
from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from leakdem.cli import EXIT_BAD_INPUT, main
from leakdem.config import CHOICES, LIMITS, RunConfig, load_profile
from leakdem.errors import ConfigError

REPO = Path(__file__).resolve().parents[1]
SCHEMA = yaml.safe_load((REPO / "workflow/schemas/config.schema.yaml").read_text())


@pytest.mark.parametrize("seepage, key, value", [
    ({"n_min": 0.9, "n_max": 0.1}, "seepage.n_min", 0.9),
    ({"n_max": 1.2}, "seepage.n_max", 1.2),
    ({"tolerance": 1e-3}, "seepage.tolerance", 1e-3),
    ({"porosity_check_interval": 0}, "seepage.porosity_check_interval", 0),
    ({"mu": 0.0}, "seepage.mu", 0.0),
    ({"cell_far_diameters": 1.0}, "seepage.cell_defect_diameters", 2.0),  # h_defect > h_far
])
def test_bad_seepage_values_are_refused_when_the_profile_loads(seepage, key, value):
    with pytest.raises(ConfigError) as exc:
        load_profile({"seepage": seepage})
    assert exc.value.key == key and exc.value.value == value
    assert f"{key} = {value!r} is not allowed: expected" in str(exc.value)


def test_a_seepage_refusal_of_a_case_names_the_case_key():
    # A water table a hair above the crown: only the seepage model, given the case, knows.
    with pytest.raises(ConfigError) as exc:
        load_profile({"cases": {"a": {"defect_width": 0.15, "gwl": 1.51}}})
    assert exc.value.key == "cases.a.gwl" and exc.value.value == 1.51
    assert "crown" in str(exc.value)


def test_a_dry_profile_is_refused_too():
    # No case has water, so no case job would ever solve; the values are still refused.
    with pytest.raises(ConfigError, match="seepage.n_min"):
        load_profile({"cases": {"dry": {"defect_width": 0.15, "gwl": 0.0}},
                      "seepage": {"n_min": 0.9, "n_max": 0.1}})


def test_an_impassable_opening_is_refused_when_the_profile_loads():
    with pytest.raises(ConfigError) as exc:
        load_profile({"cases": {"n": {"defect_width": 0.01, "gwl": 0.0}}})
    assert exc.value.key == "cases.n.defect_width" and "no particle" in str(exc.value)


def test_shear_section_is_part_of_the_run():
    raw, run = load_profile(REPO / "config/config.yaml")
    assert run.shear.normal_stresses == tuple(float(v) for v in raw["shear"]["normal_stresses"])
    with pytest.raises(ConfigError, match="shear.servo_alpha"):
        load_profile({"shear": {"servo_alpha": 0.0}})


@pytest.mark.parametrize("argv", [
    ["bed", "--out", "{tmp}/bed.h5"],
    ["shear", "--sigma-n", "100000", "--out", "{tmp}/s.h5"],
    ["calibrate", "--out", "{tmp}/c.h5"],
    ["case", "--bed", "{tmp}/bed.h5", "--case", "1", "--out", "{tmp}/c.h5"],
    ["claims", "--csv", "{tmp}/c.csv"],
])
@pytest.mark.parametrize("text, key", [("profile: x\npartciles: {particle_scale: 3}\n", "partciles"),
                                       ("profile: x\nseepage: {n_min: 0.9, n_max: 0.1}\n", "seepage.n_min")])
def test_every_entry_point_refuses_the_file_as_the_workflow_does(tmp_path, caplog, argv, text, key):
    cfg = tmp_path / "p.yaml"
    cfg.write_text(text)
    argv = [a.format(tmp=tmp_path) for a in argv] + ["--config", str(cfg)]
    assert main(argv) == EXIT_BAD_INPUT
    assert key in caplog.text
    assert not list(tmp_path.glob("*.h5")) and not list(tmp_path.glob("*.csv"))


def _section_class(section):
    from leakdem.config import (BedConfig, CalibrationConfig, CaseSpec, DemConfig, GeometryConfig, LeakageConfig,
                                ParticleConfig, SeepageConfig, ShearConfig, SweepConfig)
    from leakdem.studies.convergence import ConvergenceConfig
    from leakdem.studies.ladder import LadderConfig
    return {"geometry": GeometryConfig, "particles": ParticleConfig, "dem": DemConfig, "bed": BedConfig,
            "shear": ShearConfig, "calibration": CalibrationConfig, "leakage": LeakageConfig,
            "seepage": SeepageConfig, "sweep": SweepConfig, "convergence": ConvergenceConfig,
            "ladder": LadderConfig, "cases": CaseSpec}[section]


def _outside(lim):
    """Values just outside a range (and inside, for contrast)."""
    out = []
    if lim.low is not None:
        out.append(lim.low if lim.low_strict else lim.low - max(1e-6, abs(lim.low) * 1e-3))
    if lim.high is not None:
        out.append(lim.high if lim.high_strict else lim.high + max(1e-6, abs(lim.high) * 1e-3))
    return out


@pytest.mark.parametrize("key", sorted(LIMITS))
def test_each_declared_range_is_what_the_package_checks(key):
    """Every range of the one table is enforced by its section (a value just outside it
    is refused by its key), and the schema carries the same bounds."""
    section, name = key.split(".")
    cls = _section_class(section)
    lim = LIMITS[key]
    default = {f.name: f.default for f in dataclasses.fields(cls)}[name]
    assert lim.ok(default), f"{key}: default {default} outside its own range"
    for v in _outside(lim):
        v = int(round(v)) if isinstance(default, int) and float(v).is_integer() else v
        if isinstance(default, int) and not float(v).is_integer():
            continue  # no integer just outside a non-integer bound
        with pytest.raises(ConfigError) as exc:
            cls(**{name: v})
        assert exc.value.key == key, (key, v, exc.value.key)
    sec = SCHEMA["properties"][section]
    node = (sec.get("properties") or sec["additionalProperties"]["properties"])[name]  # cases: per case
    have = {k: float(node[k]) for k in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum") if k in node}
    assert have == {k: float(v) for k, v in lim.schema().items()}, key


@pytest.mark.parametrize("key", sorted(CHOICES))
def test_each_declared_choice_is_the_schemas_enum(key):
    section, name = key.split(".")
    assert sorted(SCHEMA["properties"][section]["properties"][name]["enum"]) == sorted(CHOICES[key])


def test_schema_and_package_agree_and_docs_check_catches_a_drift(tmp_path):
    from leakdem.docs import schema_mismatches
    assert schema_mismatches(SCHEMA) == []
    drifted = yaml.safe_load(yaml.safe_dump(SCHEMA))
    drifted["properties"]["seepage"]["properties"]["n_max"]["exclusiveMaximum"] = 2
    drifted["properties"]["geometry"]["properties"]["pipe_x"]["minimum"] = 0
    drifted["properties"]["seepage"]["properties"]["solver"]["enum"].append("gauss")
    found = "\n".join(schema_mismatches(drifted))
    assert "seepage.n_max" in found and "geometry.pipe_x" in found and "seepage.solver" in found
    # The command the suite and `make docs-table` run fails on such a schema.
    root = tmp_path / "repo"
    (root / "workflow/schemas").mkdir(parents=True)
    (root / "config").mkdir()
    (root / "workflow/schemas/config.schema.yaml").write_text(yaml.safe_dump(drifted))
    (root / "config/config.yaml").write_text((REPO / "config/config.yaml").read_text())
    (root / "docs/manual").mkdir(parents=True)
    (root / "docs/manual/configuration.md").write_text((REPO / "docs/manual/configuration.md").read_text())
    proc = subprocess.run([sys.executable, "-m", "leakdem.docs", "--check", "--root", str(root)],
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "seepage.n_max" in proc.stderr


def test_manual_table_shows_the_ranges():
    from leakdem.docs import config_table
    table = config_table(REPO)  # what docs/manual/configuration.md shows when the manual is built
    assert "| `seepage.n_min` |" in table
    row = next(line for line in table.splitlines() if line.startswith("| `seepage.n_min` |"))
    assert "allowed in (0, 1)" in row
    row = next(line for line in table.splitlines() if line.startswith("| `dem.timestep_safety` |"))
    assert "allowed in (0, 1]" in row


def test_run_config_from_dict_is_the_loader():
    assert load_profile(None)[1] == RunConfig.from_dict({})
