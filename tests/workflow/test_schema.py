"""The config schema mirrors the package's dataclasses and rejects bad input by name."""
from __future__ import annotations

import copy
import dataclasses
import typing

import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from conftest import REPO, run_snakemake
from leakdem.config import (PAPER_CASES, BedConfig, CalibrationConfig, CaseSpec, DemConfig, GeometryConfig,
                            LeakageConfig, ParticleConfig, RunConfig, SeepageConfig, ShearConfig)
from leakdem.dem.model import ContactModel
from leakdem.studies.convergence import ConvergenceConfig

SCHEMA_PATH = REPO / "workflow/schemas/config.schema.yaml"
SCHEMA = yaml.safe_load(SCHEMA_PATH.read_text())
SECTIONS = {"geometry": GeometryConfig, "particles": ParticleConfig, "contact": ContactModel,
            "dem": DemConfig, "bed": BedConfig, "shear": ShearConfig, "calibration": CalibrationConfig, "leakage": LeakageConfig,
            "seepage": SeepageConfig, "convergence": ConvergenceConfig}


def _validate(cfg):
    cfg = copy.deepcopy(cfg)
    validate(cfg, str(SCHEMA_PATH))
    return cfg


def test_top_level_sections_are_the_packages():
    assert set(SCHEMA["properties"]) == set(RunConfig.SECTIONS)
    assert SCHEMA["additionalProperties"] is False


@pytest.mark.parametrize("section", sorted(SECTIONS))
def test_section_keys_and_defaults_match_the_dataclass(section):
    cls = SECTIONS[section]
    props = SCHEMA["properties"][section]["properties"]
    assert SCHEMA["properties"][section]["additionalProperties"] is False
    fields = {f.name: f.default for f in dataclasses.fields(cls)}
    assert set(props) == set(fields)
    for name, default in fields.items():
        d = props[name]["default"]
        assert (list(d) if isinstance(d, (list, tuple)) else d) == \
            (list(default) if isinstance(default, tuple) else default), f"{section}.{name}"
        hint = typing.get_type_hints(cls)[name]
        want = {float: "number", int: "integer", bool: "boolean", str: "string", tuple: "array"}[hint]
        assert props[name]["type"] == want, f"{section}.{name}"


def test_every_key_has_a_description_and_default():
    def walk(node, path):
        for key, sub in node.get("properties", {}).items():
            assert sub.get("description"), f"{path}{key} has no description"
            assert "default" in sub, f"{path}{key} has no default"
            walk(sub, f"{path}{key}.")
    walk(SCHEMA, "")
    case = SCHEMA["properties"]["cases"]["additionalProperties"]["properties"]
    # A case's own replicate count has no default: left out, leakage.replicates holds.
    assert "default" not in case["replicates"] and "leakage.replicates" in case["replicates"]["description"]
    assert {k: v["default"] for k, v in case.items() if k != "replicates"} == \
        {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(CaseSpec()).items()}
    assert SCHEMA["properties"]["cases"]["default"] == PAPER_CASES


def test_empty_config_gets_every_default():
    cfg = _validate({})
    assert cfg["geometry"]["width"] == 8.0 and cfg["leakage"]["paper_steps"] == 3.0e6
    assert cfg["cases"]["6"] == {"defect_width": 0.15, "gwl": 4.0, "defect_angle": 0.0, "extra_defects": []}
    RunConfig.from_dict(cfg)  # the package accepts what the schema fills in


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml", "smoke.yaml"])
def test_profiles_are_valid_for_schema_and_package(name):
    cfg = _validate(yaml.safe_load((REPO / "config" / name).read_text()))
    RunConfig.from_dict(cfg)
    ShearConfig.from_dict(cfg["shear"])
    assert cfg["profile"] == name.replace(".yaml", "").replace("config", "default")


def test_unknown_key_is_rejected_by_name():
    with pytest.raises(WorkflowError, match="porosityy"):
        _validate({"bed": {"porosityy": 0.2}})
    with pytest.raises(WorkflowError, match="leakge"):
        _validate({"leakge": {}})


def test_wrong_type_is_rejected_naming_the_key():
    with pytest.raises(WorkflowError) as exc:
        _validate({"geometry": {"width": "wide"}})
    msg = str(exc.value)
    assert "width" in msg and "number" in msg
    with pytest.raises(WorkflowError, match="gwl"):
        _validate({"cases": {"1": {"defect_width": 0.13, "gwl": "high"}}})


def test_workflow_refuses_a_bad_config(workflow_copy):
    bad = workflow_copy / "config" / "bad.yaml"
    bad.write_text("profile: bad\nparticles:\n  particle_scale: two\n")
    proc = run_snakemake(workflow_copy, "-n", "--configfile", "config/bad.yaml", check=False)
    assert proc.returncode != 0
    assert "particle_scale" in proc.stdout + proc.stderr
    # Cross-key rules are the package's: an opening wider than the pipe after scaling.
    bad.write_text("profile: bad\nparticles: {particle_scale: 8.0}\n")
    proc = run_snakemake(workflow_copy, "-n", "--configfile", "config/bad.yaml", check=False)
    assert proc.returncode != 0 and "defect_width" in proc.stdout + proc.stderr


def test_manual_documents_every_config_key():
    """The manual's configuration reference (docs/manual/configuration.md) builds the
    generated table (``leakdem.docs.config_table``, the ``{config-table}`` directive),
    which names every key of the schema (one level into the study sections) and shows,
    for each, the schema default and the default profile's value (config/config.yaml), so
    the user's manual cannot fall behind the code."""
    from leakdem.docs import BEGIN, DIRECTIVE, END, PAGE, _value, config_table
    assert DIRECTIVE in (REPO / PAGE).read_text(), f"{PAGE} does not build the configuration table"
    generated = config_table(REPO)
    table = generated[generated.index(BEGIN):generated.index(END)]
    rows = {}
    for line in table.splitlines():
        if not line.startswith("| `"):
            continue  # a section's title, its table's header, blank lines
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        rows[cells[0].strip("`")] = cells
    profile = yaml.safe_load((REPO / "config/config.yaml").read_text())
    missing = []
    for section, node in SCHEMA["properties"].items():
        props = node.get("properties") if section != "cases" else None
        items = [(f"{section}.{k}", sub) for k, sub in props.items()] if props else [(section, node)]
        for key, sub in items:
            if key not in rows:
                missing.append(key)
                continue
            _, schema_col, profile_col, meaning = rows[key]
            assert schema_col == _value(sub["default"]), key
            value = profile
            for part in key.split("."):
                value = value.get(part, sub["default"]) if isinstance(value, dict) else sub["default"]
            assert profile_col.strip("*") == _value(value), key
            assert profile_col.startswith("**") == (value != sub["default"]), key
            for allowed in sub.get("enum", ()):
                assert f"`{allowed}`" in meaning, (key, allowed)
    assert not missing, f"the configuration table lacks {missing}"


@pytest.mark.parametrize("key, cls, field", [
    ("contact.dashpot_mode", ContactModel, "dashpot_mode"),
    ("seepage.solver", SeepageConfig, "solver"),
    ("seepage.porosity_method", SeepageConfig, "porosity_method"),
    ("seepage.force_model", SeepageConfig, "force_model"),
    ("leakage.time_scaling", LeakageConfig, "time_scaling"),
])
def test_enum_values_are_the_codes(key, cls, field):
    """The allowed values the schema (and so the manual's table) lists are exactly those the
    package accepts: each listed value passes the package's own validation, another is
    refused naming the key and the value."""
    from leakdem.errors import ConfigError
    from leakdem.seepage import SeepageParams
    section, name = key.split(".")
    allowed = SCHEMA["properties"][section]["properties"][name]["enum"]

    for value in allowed:
        cls(**{field: value})
        if cls is SeepageConfig:  # the seepage model accepts them too
            SeepageParams(**{field: value})
    with pytest.raises(ConfigError) as exc:
        cls(**{field: "no_such_value"})
    assert key in str(exc.value) and "no_such_value" in str(exc.value)
    assert all(a in str(exc.value) for a in allowed)


def test_workflow_refuses_bad_seepage_values_before_any_job(workflow_copy):
    """Values only the seepage model checks used to pass `snakemake -n` and fail when the
    first case job started, after the shear tests and the bed had run."""
    bad = workflow_copy / "config" / "bad.yaml"
    text = (REPO / "config/smoke.yaml").read_text().replace("profile: smoke", "profile: bad")
    bad.write_text(text + "\nseepage:\n  n_min: 0.9\n  n_max: 0.1\n" if "\nseepage:" not in text else
                   text.replace("\nseepage:", "\nseepage:\n  n_min: 0.9\n  n_max: 0.1", 1))
    proc = run_snakemake(workflow_copy, "-n", "--configfile", "config/bad.yaml", check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "seepage.n_min = 0.9 is not allowed" in out and "n_max" in out
    assert "Job stats" not in out
