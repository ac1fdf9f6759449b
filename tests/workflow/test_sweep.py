"""Parameter sweeps: the `sweep` section expands into cases, is refused by name when
wrong, plans one case job per point and replicate, and tabulates the artefacts."""
from __future__ import annotations

import csv
import dataclasses
import os
import subprocess
import sys
import typing

import pytest
import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from conftest import REPO, job_counts, run_snakemake
from leakdem.config import PAPER_CASES, CaseSpec, RunConfig, SweepConfig
from leakdem.errors import ConfigError
from leakdem.naming import case_key, sweep_case_name

SCHEMA_PATH = REPO / "workflow/schemas/config.schema.yaml"
SWEEP = {"defect_widths": [0.13, 0.15, 0.17, 0.20], "gwls": [0.0, 3.0, 4.0], "replicates": 1}


def _run(sweep, **sections):
    return RunConfig.from_dict({"sweep": sweep, **sections})


def test_empty_sweep_changes_nothing():
    for sweep in (None, {}, {"defect_widths": [], "gwls": [], "replicates": 1}):
        run = _run(sweep)
        assert not run.sweep.active
        assert run.sweep_cases() == {}
        assert {k: dataclasses.asdict(v) for k, v in run.cases.items()} == \
            {k: {**v, "defect_angle": 0.0, "extra_defects": ()} for k, v in PAPER_CASES.items()}


def test_sweep_expands_into_the_cartesian_product_after_the_explicit_cases():
    run = _run(SWEEP)
    sweep = run.sweep_cases()
    assert len(sweep) == 12
    assert list(sweep)[:4] == ["sweep_W0.13_gwl0", "sweep_W0.13_gwl3", "sweep_W0.13_gwl4", "sweep_W0.15_gwl0"]
    assert sweep["sweep_W0.2_gwl3"] == CaseSpec(defect_width=0.2, gwl=3.0)
    assert list(run.cases)[:6] == list(PAPER_CASES)   # explicit cases first, unchanged
    assert len(run.cases) == 6 + 12
    # A point equal to an explicit case has its artefact key: case 2 = sweep_W0.15_gwl4.
    assert case_key(sweep["sweep_W0.15_gwl4"]) == case_key(run.cases["2"]) == "W0.15_gwl4_r0"


def test_sweep_case_names():
    assert sweep_case_name(0.2, 3.0) == "sweep_W0.2_gwl3"
    assert sweep_case_name(0.125, 0) == "sweep_W0.125_gwl0"
    assert sweep_case_name(0.15, 3.5) == "sweep_W0.15_gwl3.5"


def test_effective_config_with_a_named_sweep_case_is_accepted():
    # The same case written out by hand is fine; other settings under its name are not.
    run = RunConfig.from_dict({"sweep": SWEEP, "cases": {"sweep_W0.2_gwl3": {"defect_width": 0.2, "gwl": 3.0}}})
    assert len(run.cases) == 12
    with pytest.raises(ConfigError) as exc:
        RunConfig.from_dict({"sweep": SWEEP, "cases": {"sweep_W0.2_gwl3": {"defect_width": 0.2, "gwl": 4.0}}})
    assert exc.value.key == "cases.sweep_W0.2_gwl3"


@pytest.mark.parametrize("sweep, sections, key", [
    ({"defect_widths": [0.15]}, {}, "sweep.gwls"),                       # one list empty
    ({"gwls": [4.0]}, {}, "sweep.defect_widths"),
    ({"defect_widths": [0.15, 0.0], "gwls": [4.0]}, {}, "sweep.defect_widths"),   # not > 0
    ({"defect_widths": [-0.1], "gwls": [4.0]}, {}, "sweep.defect_widths"),
    ({"defect_widths": [1.2], "gwls": [4.0]}, {}, "sweep.defect_widths"),         # wider than the pipe
    ({"defect_widths": [0.15], "gwls": [4.0]}, {"particles": {"particle_scale": 7.0}},
     "sweep.defect_widths"),                                             # ... after scaling
    ({"defect_widths": [0.01], "gwls": [4.0]}, {}, "sweep.defect_widths"),        # < the smallest disk
    ({"defect_widths": [0.15], "gwls": [4.5]}, {}, "sweep.gwls"),                # above the box
    ({"defect_widths": [0.15], "gwls": [-1.0]}, {}, "sweep.gwls"),
    ({"defect_widths": [0.15, 0.15], "gwls": [4.0]}, {}, "sweep.defect_widths"),  # duplicates
    ({"defect_widths": ["wide"], "gwls": [4.0]}, {}, "sweep.defect_widths"),
    ({"defect_widths": [0.15], "gwls": [True]}, {}, "sweep.gwls"),
    ({"defect_widths": [0.15], "gwls": [4.0], "replicates": 0}, {}, "sweep.replicates"),
    ({"defect_widths": [0.15], "gwls": [4.0], "widths": [0.1]}, {}, "sweep.widths"),  # unknown key
    ([0.15], {}, "sweep"),
])
def test_bad_sweep_is_refused_naming_the_key(sweep, sections, key):
    with pytest.raises(ConfigError) as exc:
        _run(sweep, **sections)
    assert exc.value.key == key


def test_schema_sweep_block_mirrors_the_dataclass():
    schema = yaml.safe_load(SCHEMA_PATH.read_text())["properties"]["sweep"]
    assert schema["additionalProperties"] is False
    fields = {f.name: f.default for f in dataclasses.fields(SweepConfig)}
    assert set(schema["properties"]) == set(fields)
    hints = typing.get_type_hints(SweepConfig)
    for name, default in fields.items():
        prop = schema["properties"][name]
        assert (list(default) if isinstance(default, tuple) else default) == prop["default"], name
        assert prop["type"] == {tuple: "array", int: "integer"}[hints[name]], name
    cfg = {"sweep": {"defect_widths": [0.15]}}
    validate(cfg, str(SCHEMA_PATH))
    assert cfg["sweep"] == {"defect_widths": [0.15], "gwls": [], "replicates": 1, "defect_angles": []}
    for bad, word in (({"gwl": [1.0]}, "gwl"), ({"gwls": [-1.0]}, "-1.0"), ({"replicates": 0}, "0")):
        with pytest.raises(WorkflowError, match=word):
            validate({"sweep": bad}, str(SCHEMA_PATH))


def _profile(cwd, sweep, name="sw", base="config/config.yaml", **edits):
    cfg = yaml.safe_load((cwd / base).read_text())
    cfg.pop("convergence", None)
    cfg["profile"] = name
    cfg["sweep"] = sweep
    cfg.update(edits)
    (cwd / "config" / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    return f"config/{name}.yaml"


def test_dry_run_plans_one_case_job_per_point(workflow_copy):
    prof = _profile(workflow_copy, SWEEP)
    out = run_snakemake(workflow_copy, "-n", "-p", "sweep", "--configfile", prof).stdout
    assert job_counts(out) == {"calibrate": 1, "bed": 1, "case": 12, "sweep": 1}  # the calibrated material
    for w in ("0.13", "0.15", "0.17", "0.2"):
        for g in ("0", "3", "4"):
            assert f"results/sw/cases/W{w}_gwl{g}_r0.h5" in out
    assert "--case sweep_W0.2_gwl3=results/sw/cases/W0.2_gwl3_r0.h5" in out
    # The default target is untouched by the sweep.
    out = run_snakemake(workflow_copy, "-n", "--configfile", prof).stdout
    assert job_counts(out)["case"] == 25 and "sweep" not in job_counts(out)


def test_sweep_replicates_add_jobs(workflow_copy):
    prof = _profile(workflow_copy, dict(SWEEP, replicates=2))
    out = run_snakemake(workflow_copy, "-n", "-p", "sweep", "--configfile", prof).stdout
    assert job_counts(out)["case"] == 24
    assert "W0.2_gwl3_r1.h5" in out and "--replicate 1" in out


def test_sweep_target_without_a_sweep_says_so(workflow_copy):
    proc = run_snakemake(workflow_copy, "-j1", "sweep", check=False)
    assert proc.returncode != 0
    assert "sweep.defect_widths" in proc.stdout + proc.stderr


def test_bad_sweep_stops_the_workflow_naming_the_key(workflow_copy):
    prof = _profile(workflow_copy, {"defect_widths": [0.15], "gwls": [4.5]})
    proc = run_snakemake(workflow_copy, "-n", "sweep", "--configfile", prof, check=False)
    assert proc.returncode != 0 and "sweep.gwls" in proc.stdout + proc.stderr


def test_sweep_shares_artefacts_with_explicit_cases(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    prof = _profile(cwd, SWEEP)
    run_snakemake(cwd, "-j2", "--configfile", prof, env=env)   # the six paper cases (five jobs)
    plan = job_counts(run_snakemake(cwd, "-n", "sweep", "--configfile", prof, env=env).stdout)
    # Cases 1-6 are the sweep points (0.13|0.15|0.17, 4), (0.15, 0) and (0.15, 3).
    assert plan == {"case": 12 - 5, "sweep": 1}
    run_snakemake(cwd, "-j2", "sweep", "--configfile", prof, env=env)
    assert job_counts(run_snakemake(cwd, "-n", "sweep", "--configfile", prof, env=env).stdout) == {}


def test_sweep_table_and_plot_from_artefacts(tmp_path):
    from fabricate import make_case
    args = []
    for w in (0.13, 0.15, 0.17):
        for g in (0.0, 4.0):
            for r in (0, 1):
                p = tmp_path / f"{case_key({'defect_width': w, 'gwl': g}, r)}.h5"
                make_case(p, sweep_case_name(w, g), w, g, gwl_max=4.0, seed=1 + r)
                args += ["--case", f"{sweep_case_name(w, g)}={p}"]
    out_csv, out_png = tmp_path / "sweep.csv", tmp_path / "sweep.png"
    proc = subprocess.run([sys.executable, "-m", "leakdem.cli", "sweep", *args, "--csv", str(out_csv),
                           "--out", str(out_png)], capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader(open(out_csv)))
    assert len(rows) == 12
    assert rows[0]["case"] == "sweep_W0.13_gwl0" and rows[0]["key"] == "W0.13_gwl0_r0"
    from leakdem.studies.sweep import COLUMNS
    assert list(rows[0]) == [c for c, _, _ in COLUMNS]
    # Each value is the artefact's own: its summary, the last sample or the largest of a
    # series, as the column says (read here straight from the file, not through the study).
    import h5py
    import numpy as np
    for r in rows:
        with h5py.File(tmp_path / f"{r['key']}.h5") as f:
            szz = f["series/peak_szz"][()]
            def final(k):  # the summary attribute the case writer sets, else the last sample
                return float(f.attrs[k]) if k in f.attrs else float(f[f"series/{k}"][-1])
            assert float(r["max_settlement"]) == pytest.approx(final("max_settlement"), rel=1e-5)  # csv: 6 digits
            assert float(r["removed_mass"]) == pytest.approx(final("removed_mass"), rel=1e-5)  # csv: 6 digits
            assert float(r["peak_szz"]) == pytest.approx(float(np.nanmax(szz)), rel=1e-5)  # csv: 6 digits
            assert float(r["peak_szz_final"]) == pytest.approx(float(szz[-1]), rel=1e-5)  # csv: 6 digits
            assert float(r["pit_depth"]) == pytest.approx(float(f["series/pit_depth"][-1]), rel=1e-5)  # csv: 6 digits
            assert float(r["t_onset"]) == pytest.approx(float(f["stages"].attrs["t_onset"]), rel=1e-5)  # csv: 6 digits
    # The fabricated series are not flat: the largest and the final stress differ, so the
    # two columns are told apart.
    assert any(float(r["peak_szz"]) > 1.01 * float(r["peak_szz_final"]) for r in rows)
    assert {r["replicate"] for r in rows} == {"0", "1"}
    assert out_png.stat().st_size > 1000


def test_sweep_command_refuses_missing_artefacts(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "leakdem.cli", "sweep", "--case", f"a={tmp_path}/none.h5",
                           "--csv", str(tmp_path / "s.csv")], capture_output=True, text=True)
    assert proc.returncode == 2 and "none.h5" in proc.stderr
    assert not (tmp_path / "s.csv").exists()
