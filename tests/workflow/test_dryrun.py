"""Dry runs plan the expected jobs; config changes rerun exactly what depends on them."""
from __future__ import annotations

import yaml

from conftest import job_counts, run_snakemake


def _expected(n_sigma, n_cases, n_beds=0):
    out = {"shear_test": n_sigma, "shear_fit": 1, "calibrate": 1, "bed": 1, "case": n_cases, "figures": 1,
           "claims": 1, "report": 1, "all": 1}
    if n_beds:
        out["bed_replicate"] = n_beds
    return out


def test_default_profile_plans_every_job(workflow_copy):
    out = run_snakemake(workflow_copy, "-n").stdout
    # Six cases, case 6 = case 2, every one on five packings.
    assert job_counts(out) == _expected(4, 25, 4)
    assert "results/default/cases/W0.15_gwl4_r0.h5" in out
    assert "results/default/shear/sigma_100000.h5" in out


def test_paper_profile_plans_every_job(workflow_copy):
    out = run_snakemake(workflow_copy, "-n", "--configfile", "config/paper.yaml").stdout
    assert job_counts(out) == _expected(4, 5)
    assert "results/paper/report.md" in out
    run_snakemake(workflow_copy, "-S", "--configfile", "config/paper.yaml")  # records it; a dry run does not
    eff = yaml.safe_load((workflow_copy / "results/paper/config.yaml").read_text())
    assert eff["particles"]["particle_scale"] == 1.0
    assert eff["leakage"]["paper_steps"] == 3.0e6


def test_smoke_profile_is_not_merged_with_the_default(workflow_copy):
    out = run_snakemake(workflow_copy, "-n", "--configfile", "config/smoke.yaml").stdout
    assert job_counts(out) == _expected(2, 3)
    run_snakemake(workflow_copy, "-S", "--configfile", "config/smoke.yaml")
    eff = yaml.safe_load((workflow_copy / "results/smoke/config.yaml").read_text())
    assert set(eff["cases"]) == {"1", "2", "4"}          # not the default's six
    assert eff["particles"]["particle_scale"] == 2.0
    assert eff["bed"]["porosity"] == 0.16                # schema default filled in


def test_replicates_add_case_jobs(workflow_copy):
    def two(c):
        c["leakage"]["replicates"] = 2
    out = run_snakemake(workflow_copy, "-n", "--configfile", _edited_config(workflow_copy, two)).stdout
    assert job_counts(out)["case"] == 5 * 2         # every case on two packings
    assert job_counts(out)["bed_replicate"] == 1   # replicates run on their own packings
    assert "W0.15_gwl4_r1.h5" in out and "beds/bed_r1.h5" in out


def test_a_case_can_ask_for_its_own_replicates(workflow_copy):
    def baseline_three(c):
        c["cases"]["2"]["replicates"] = 3
        c["cases"]["1"]["replicates"] = 1
    out = run_snakemake(workflow_copy, "-n", "-p", "--configfile", _edited_config(workflow_copy, baseline_three)).stdout
    counts = job_counts(out)
    # case 1 on one packing, 3, 4, 5 on five; case 2 asks for three, but case 6 (its settings) runs on five
    assert counts["case"] == 1 + 3 * 5 + 5 and counts["bed_replicate"] == 4
    assert "--seed 3" in out and "--case 2=results/default/cases/W0.15_gwl4_r2.h5" in out
    assert "W0.13_gwl4_r1" not in out


def test_bad_case_replicates_refused(workflow_copy):
    def bad(c):
        c["cases"]["2"]["replicates"] = 0
    proc = run_snakemake(workflow_copy, "-n", "--configfile", _edited_config(workflow_copy, bad), check=False)
    assert proc.returncode != 0 and "replicates" in proc.stdout + proc.stderr


def _run_all(cwd, env, *args):
    run_snakemake(cwd, "-j2", *args, env=env)


def _replan(cwd, env, cfg_file):
    # Other settings beside finished artefacts are refused unless the user asks.
    return job_counts(run_snakemake(cwd, "-n", "--configfile", cfg_file, "--config", "overwrite=true",
                                    env=env).stdout)


def _edited_config(cwd, edit, name="edited.yaml"):
    cfg = yaml.safe_load((cwd / "config/config.yaml").read_text())
    edit(cfg)
    p = cwd / "config" / name
    p.write_text(yaml.safe_dump(cfg))
    return f"config/{name}"


def test_one_case_change_reruns_only_that_case(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    base = _edited_config(cwd, lambda c: None, "base.yaml")
    _run_all(cwd, env, "--configfile", base)
    assert _replan(cwd, env, base) == {}  # nothing changed: nothing to do

    def gwl(c):
        c["cases"]["1"]["gwl"] = 3.5
    changed = _edited_config(cwd, gwl)
    plan = _replan(cwd, env, changed)
    assert plan == {"case": 5, "figures": 1, "claims": 1, "report": 1, "all": 1}   # case 1 on its five packings


def test_changes_reach_exactly_their_dependants(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    base = _edited_config(cwd, lambda c: None, "base.yaml")
    _run_all(cwd, env, "--configfile", base)

    # Seepage settings matter only to the cases with water (4 of the 5 simulations).
    def seep(c):
        c["seepage"] = {"coupling_interval": 50}
    assert _replan(cwd, env, _edited_config(cwd, seep, "seep.yaml"))["case"] == 4 * 5  # on five packings each

    # A shear setting reruns the shear tests and what uses them: the calibration is made
    # on the same box, so the calibrated bed and cases too (with contact.source table2,
    # no case: tests/workflow/test_calibration_chain.py).
    def shear(c):
        c["shear"]["shear_velocity"] = 0.01
    plan = _replan(cwd, env, _edited_config(cwd, shear, "shear.yaml"))
    assert plan.get("shear_test") == 4 and plan["calibrate"] == 1 and plan["bed"] == 1 and plan["case"] == 25

    def shear_table2(c):
        c["shear"]["shear_velocity"] = 0.01
        c.setdefault("contact", {})["source"] = "table2"
    base2 = _edited_config(cwd, lambda c: c.setdefault("contact", {}).update(source="table2"), "base2.yaml")
    _run_all(cwd, env, "--configfile", base2, "--config", "overwrite=true")
    plan = _replan(cwd, env, _edited_config(cwd, shear_table2, "shear2.yaml"))
    assert plan.get("shear_test") == 4 and "case" not in plan and "bed" not in plan and "calibrate" not in plan
    _run_all(cwd, env, "--configfile", base, "--config", "overwrite=true")

    # Engine threads change no result: nothing reruns.
    def threads(c):
        c["dem"] = {"threads": 1}
    assert _replan(cwd, env, _edited_config(cwd, threads, "threads.yaml")) == {}

    # Case 2 moved onto case 5's settings: case 6 keeps W0.15_gwl4 and case 5's
    # artefacts (the same five packings) are reused, so no case runs again.
    def move(c):
        c["cases"]["2"]["gwl"] = 3.0
    plan = _replan(cwd, env, _edited_config(cwd, move, "move.yaml"))
    assert "case" not in plan and "bed" not in plan and plan.get("report") == 1

    # The particle size changes everything.
    def scale(c):
        c["particles"]["particle_scale"] = c["particles"]["particle_scale"] + 1.0
    plan = _replan(cwd, env, _edited_config(cwd, scale, "scale.yaml"))
    assert plan["bed"] == 1 and plan["bed_replicate"] == 4 and plan["case"] == 25 and plan["shear_test"] == 4


def test_case_jobs_resume_their_own_checkpoint(workflow_copy):
    """Every case job passes --auto-resume, so a retried job (profiles' retries, a job
    killed at its wall time) continues from its last checkpoint."""
    out = run_snakemake(workflow_copy, "-n", "-p", "--configfile", "config/smoke.yaml").stdout
    cases = [line for line in out.splitlines() if " leakdem case " in line]
    assert cases and all("--auto-resume" in line and "--work-dir" in line for line in cases)
