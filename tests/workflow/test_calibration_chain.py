"""The direct-shear calibration feeds the chain: with contact.source calibrated its
artefact is an input of the bed, every case and the claims/report, so a new target
reruns calibrate -> bed -> cases -> figures/claims/report and not the shear tests
(Table 2's own angle); with table2 nothing downstream depends on it."""
from __future__ import annotations

import yaml

from conftest import job_counts, run_snakemake

# The default profile: five distinct cases, the baseline on four packings (three more beds).
DOWNSTREAM = {"calibrate": 1, "bed": 1, "bed_replicate": 4, "case": 25, "figures": 1, "claims": 1, "report": 1,
              "all": 1}


def _config(cwd, name, edit=None, base=None):
    cfg = base or yaml.safe_load((cwd / "config/config.yaml").read_text())
    cfg = yaml.safe_load(yaml.safe_dump(cfg))
    if edit:
        edit(cfg)
    (cwd / "config" / name).write_text(yaml.safe_dump(cfg))
    return f"config/{name}", cfg


def _plan(cwd, env, cfg_file):
    proc = run_snakemake(cwd, "-n", "--configfile", cfg_file, "--config", "overwrite=true", env=env)
    return job_counts(proc.stdout), proc.stdout


def test_target_change_reruns_calibration_bed_cases_and_tables_only(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    base, cfg = _config(cwd, "base.yaml")
    assert cfg.get("contact", {}).get("source", "calibrated") == "calibrated"
    proc = run_snakemake(cwd, "-j2", "--configfile", base, env=env)
    first = job_counts(proc.stdout + proc.stderr)
    assert first["calibrate"] == 1 and first["shear_test"] == 4
    R = cwd / "results/default"
    # The fake CLI writes its command line into its outputs: who was given the calibration.
    cal = "--calibration results/default/calibration.h5"
    assert "calibrate --config results/default/config.yaml" in (R / "calibration.h5").read_text()
    for out in ["bed.h5", "claims.csv", "report.md"] + [f"cases/{p.name}" for p in (R / "cases").iterdir()]:
        assert cal in (R / out).read_text(), out
    for p in (R / "shear").iterdir():
        assert "--calibration" not in p.read_text()
    assert _plan(cwd, env, base)[0] == {}

    def target(c):
        c.setdefault("calibration", {})["target_deg"] = 28.9
    plan, out = _plan(cwd, env, _config(cwd, "target.yaml", target, cfg)[0])
    assert plan == DOWNSTREAM, out
    assert "shear_test" not in plan and "shear_fit" not in plan

    # Any setting of the search does the same; the shear box reruns the tests too.
    for name, edit in (("tol", lambda c: c.setdefault("calibration", {}).update(tol_deg=0.5)),
                       ("knobs", lambda c: c.setdefault("calibration", {}).update(
                           knobs=["friction", "stiffness_ratio"])),
                       ("trials", lambda c: c.setdefault("calibration", {}).update(max_trials=3))):
        assert _plan(cwd, env, _config(cwd, f"{name}.yaml", edit, cfg)[0])[0] == DOWNSTREAM, name
    plan = _plan(cwd, env, _config(cwd, "box.yaml", lambda c: c["shear"].update(shear_velocity=0.01), cfg)[0])[0]
    assert plan == {**DOWNSTREAM, "shear_test": 4, "shear_fit": 1}


def test_table2_source_takes_no_calibration(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env

    def table2(c):
        c.setdefault("contact", {})["source"] = "table2"
    base, cfg = _config(cwd, "table2.yaml", table2)
    proc = run_snakemake(cwd, "-j2", "--configfile", base, env=env)
    first = job_counts(proc.stdout + proc.stderr)
    assert "calibrate" not in first and first["bed"] == 1 and first["shear_test"] == 4
    R = cwd / "results/default"
    assert not (R / "calibration.h5").exists()
    for out in ["bed.h5", "claims.csv", "report.md"] + [f"cases/{p.name}" for p in (R / "cases").iterdir()]:
        assert "--calibration" not in (R / out).read_text(), out
    # The target is nobody's input now.
    plan, out = _plan(cwd, env, _config(cwd, "t2target.yaml",
                                        lambda c: c.setdefault("calibration", {}).update(target_deg=28.9), cfg)[0])
    assert plan == {}, out
    # Switching to the calibrated material reruns what uses it, not Table 2's shear tests.
    plan, out = _plan(cwd, env, _config(cwd, "back.yaml", lambda c: c["contact"].update(source="calibrated"), cfg)[0])
    assert plan == DOWNSTREAM, out


def test_bad_calibration_settings_are_refused_before_any_job(workflow_copy):
    cwd = workflow_copy
    for edit, words in (
            (lambda c: c.setdefault("calibration", {}).update(knobs=["friction", "mu"]), ("knobs", "mu")),
            (lambda c: c.setdefault("contact", {}).update(source="paper"), ("source", "paper")),
            (lambda c: c.setdefault("calibration", {}).update(tol_deg=0.0), ("tol_deg",)),
            # Beyond the schema: the package's own check names key, value and what is allowed.
            (lambda c: c.setdefault("calibration", {}).update(friction_bounds=[0.5, 0.1]),
             ("calibration.friction_bounds", "[0.5, 0.1]", "low < high")),
            (lambda c: c.setdefault("calibration", {}).update(knobs=["friction", "friction"]),
             ("knobs", "non-unique"))):
        name, _ = _config(cwd, "bad.yaml", edit)
        proc = run_snakemake(cwd, "-n", "--configfile", name, check=False)
        err = proc.stdout + proc.stderr
        assert proc.returncode != 0 and "Job stats" not in err, words
        for w in words:
            assert w in err, (w, err[-2000:])
