"""The cluster profiles: profiles/cluster-generic runs real jobs through submit and status
commands (a stand-in PBS on this machine, tests/workflow/fake_cluster/), and
profiles/slurm names only rules and resources the workflow has."""
from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import time

import pytest
import yaml

from conftest import BIN, REPO, copy_workflow, job_counts, run_snakemake

FAKE_PBS = REPO / "tests/workflow/fake_cluster"
GENERIC = REPO / "profiles/cluster-generic"
SLURM = REPO / "profiles/slurm"
STATUS = GENERIC / "pbs-status.py"
# Resources the SLURM plugin reads besides the rules' own (mem_mb, runtime).
SLURM_RESOURCES = {"slurm_account", "slurm_partition", "slurm_extra", "constraint", "nodes", "tasks",
                   "cpus_per_task", "mem_mb_per_cpu", "gres", "clusters"}
pytestmark = pytest.mark.skipif(shutil.which("bash") is None, reason="the stand-in batch system needs bash")


def _pbs_env(tmp_path, path_first=()):
    env = dict(os.environ)
    env["FAKE_PBS_DIR"] = str(tmp_path / "pbs")
    env["PATH"] = os.pathsep.join([*map(str, path_first), str(FAKE_PBS), str(BIN), env.get("PATH", "")])
    env["NUMBA_NUM_THREADS"] = "1"
    return env


def _requests(env) -> list[dict]:
    d = env["FAKE_PBS_DIR"]
    return [json.loads(open(os.path.join(d, f)).read()) for f in sorted(os.listdir(d)) if f.endswith(".json")]


def _exit_code(env, jobid):
    return int(open(os.path.join(env["FAKE_PBS_DIR"], f"{jobid}.exit")).read())


def _workflow(tmp_path):
    wf = copy_workflow(tmp_path / "wf")
    shutil.copytree(REPO / "profiles", wf / "profiles")
    return wf


def _cluster_run(wf, env, *args, check=True, timeout=900):
    return run_snakemake(wf, "--profile", "profiles/cluster-generic", "--seconds-between-status-checks", "1",
                         "--latency-wait", "5", *args, env=env, check=check, timeout=timeout)


# ---- the stand-in batch system and the profile's status script ----------------------

def _status(env, jobid):
    return subprocess.run([str(STATUS), jobid], env=env, capture_output=True, text=True, check=True).stdout


def _submit(env, tmp_path, body, name="t"):
    script = tmp_path / f"{name}.sh"
    script.write_text(f"#!/bin/sh\n{body}\n")
    return subprocess.run(["qsub", "-N", name, "-l", "select=1:ncpus=1:mem=100mb", "-l", "walltime=1:00",
                           "-o", str(tmp_path / f"{name}.out"), str(script)],
                          env=env, capture_output=True, text=True, check=True).stdout.strip()


def _wait(env, jobid, timeout=20):
    t0 = time.time()
    while _status(env, jobid) == "running\n" and time.time() - t0 < timeout:
        time.sleep(0.1)
    return _status(env, jobid)


def test_status_script_answers_from_the_exit_code(tmp_path):
    env = _pbs_env(tmp_path)
    ok = _submit(env, tmp_path, "echo hello", "ok")
    bad = _submit(env, tmp_path, "exit 3", "bad")
    slow = _submit(env, tmp_path, "sleep 60", "slow")
    assert _wait(env, ok) == "success\n"
    assert _wait(env, bad) == "failed\n"
    assert _status(env, slow) == "running\n"
    subprocess.run(["qdel", slow], env=env, check=True)
    assert _wait(env, slow) == "failed\n"
    assert (tmp_path / "ok.out").read_text() == "hello\n"   # delivered at the end, like PBS
    # A job the server no longer knows counts as failed, with the reason on stderr (one
    # try here; the script itself retries three times, 5 s apart).
    code = ("import importlib.util, sys; spec = importlib.util.spec_from_file_location('s', sys.argv[1]); "
            "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m); "
            "print(m.status('999.fake', tries=1))")
    proc = subprocess.run([sys.executable, "-c", code, str(STATUS)], env=env, capture_output=True, text=True)
    assert proc.stdout == "failed\n" and "999.fake" in proc.stderr


def test_stand_in_qsub_refuses_a_malformed_request(tmp_path):
    env = _pbs_env(tmp_path)
    script = tmp_path / "j.sh"
    script.write_text("true\n")
    proc = subprocess.run(["qsub", "-l", "select=1:ncpus=:mem=1000mb", "-l", "walltime=5:00", "-o", "x",
                           str(script)], env=env, capture_output=True, text=True)
    assert proc.returncode != 0 and "ncpus" in proc.stderr


# ---- the workflow through the generic profile ----------------------------------------

@pytest.mark.slow
def test_generic_profile_runs_a_sweep_through_submit_and_status(tmp_path):
    """calibration, bed, one case and the sweep table, each submitted, polled and finished for real.

    The whole smoke chain already runs locally in test_smoke_workflow.py; this sub-target
    (about 40 s) covers every step of the cluster path: the submit template with threads,
    memory, runtime and log, status polling, and a sweep point sharing an explicit
    case's artefact (the smoke profile's case 4 = sweep_W0.3_gwl0)."""
    wf = _workflow(tmp_path)
    cfg = yaml.safe_load((wf / "config/smoke.yaml").read_text())
    cfg["profile"] = "smoke-cluster"
    cfg["sweep"] = {"defect_widths": [0.30], "gwls": [0.0]}
    cfg["calibration"] = {**cfg.get("calibration", {}), "max_trials": 1}  # one trial: the rule, not a search
    (wf / "config/smoke-cluster.yaml").write_text(yaml.safe_dump(cfg))
    env = _pbs_env(tmp_path)
    proc = _cluster_run(wf, env, "sweep", "--configfile", "config/smoke-cluster.yaml", check=False)
    R = wf / "results/smoke-cluster"
    if proc.returncode != 0:
        logs = "\n".join(f"--- {p}\n{p.read_text()[-2000:]}" for p in R.glob("logs/**/*") if p.is_file())
        raise AssertionError(f"cluster run failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}\n{logs}")
    reqs = {r["N"]: r for r in _requests(env)}
    assert set(reqs) == {"smk.calibrate", "smk.bed", "smk.case", "smk.sweep"}
    assert reqs["smk.calibrate"]["resources"]["ncpus"] == "2"      # two normal stresses at a time
    assert reqs["smk.bed"]["resources"]["ncpus"] == "2"            # the rule's threads
    assert reqs["smk.case"]["resources"]["ncpus"] == "1"
    for r in reqs.values():
        assert re.fullmatch(r"\d+mb", r["resources"]["mem"]) and int(r["resources"]["mem"][:-2]) >= 1000
        assert int(r["resources"]["walltime"].split(":")[0]) >= 10
    # The jobs ran as the batch system's, and their output reached <log>.cluster.
    for jobid in ("1.fake", "2.fake", "3.fake", "4.fake"):
        assert _exit_code(env, jobid) == 0
    assert (R / "logs/cases/W0.3_gwl0_r0.log.cluster").exists()
    assert (R / "logs/bed.log.cluster").exists()
    assert "Submitted job" in proc.stdout + proc.stderr
    assert "--case 4 " in proc.stdout + proc.stderr                # the shared artefact ran as case 4
    rows = list(csv.DictReader(open(R / "sweep.csv")))
    assert [(r["case"], r["key"]) for r in rows] == [("sweep_W0.3_gwl0", "W0.3_gwl0_r0")]
    assert int(rows[0]["removed_count"]) > 0 and float(rows[0]["duration"]) > 1.0
    assert (R / "sweep.png").stat().st_size > 1000
    again = run_snakemake(wf, "-n", "sweep", "--configfile", "config/smoke-cluster.yaml").stdout
    assert job_counts(again) == {}


def test_a_failing_job_is_reported_through_the_status_command(tmp_path):
    wf = _workflow(tmp_path)
    fake = tmp_path / "fakebin"
    fake.mkdir()
    exe = fake / "leakdem"
    exe.write_text("#!/bin/sh\necho 'simulated failure' >&2\nexit 3\n")
    exe.chmod(0o755)
    env = _pbs_env(tmp_path, path_first=[fake])
    proc = _cluster_run(wf, env, "results/smoke/shear/sigma_50000.h5", "--retries", "0",
                        "--configfile", "config/smoke.yaml", check=False, timeout=300)
    assert proc.returncode != 0
    assert _exit_code(env, "1.fake") != 0
    assert "Error in rule shear_test" in proc.stdout + proc.stderr
    assert not (wf / "results/smoke/shear/sigma_50000.h5").exists()


# ---- the profiles name what exists --------------------------------------------------

def _rules() -> dict:
    """``{rule: set of resources it declares}`` from the Snakefile and the rule files."""
    rules = {}
    for f in [REPO / "Snakefile", *sorted((REPO / "workflow/rules").glob("*.smk"))]:
        text = f.read_text()
        for m in re.finditer(r"^\s*rule (\w+):\n(.*?)(?=^\s*rule \w+:|\Z)", text, re.M | re.S):
            res = re.search(r"^\s*resources:\n((?:\s+\w+=.*\n)+)", m.group(2), re.M)
            names = set(re.findall(r"^\s+(\w+)=", res.group(1), re.M)) if res else set()
            rules.setdefault(m.group(1), set()).update(names)
    return rules


@pytest.mark.parametrize("profile", [GENERIC, SLURM])
def test_profile_names_only_existing_rules_and_resources(profile):
    prof = yaml.safe_load((profile / "config.yaml").read_text())
    rules = _rules()
    assert {"bed", "case", "shear_test", "shear_fit", "calibrate", "figures", "claims", "report", "sweep"} <= set(rules)
    declared = set().union(*rules.values())
    assert declared == {"mem_mb", "runtime"}
    for rule in prof.get("set-threads") or {}:
        assert rule in rules, rule
    for rule, res in (prof.get("set-resources") or {}).items():
        assert rule in rules, rule
        for name in res:
            # A rule's own mem_mb/runtime is computed from the profile: a value here
            # would silently replace it, so only rules that declare none get one.
            assert name in SLURM_RESOURCES or (name in declared and not rules[rule]), (rule, name)
    for name in prof.get("default-resources") or {}:
        assert name in declared | SLURM_RESOURCES, name
    # Every rule that runs a simulation or reads the artefacts declares what it needs;
    # the study tables are small.
    for rule, res in rules.items():
        if rule not in ("all", "sweep", "convergence", "ladder", "change_ladder", "anchor"):
            assert res == {"mem_mb", "runtime"}, rule


def test_generic_profile_is_the_stand_ins_interface():
    prof = yaml.safe_load((GENERIC / "config.yaml").read_text())
    assert prof["executor"] == "cluster-generic"
    for key in ("{threads}", "{resources.mem_mb}", "{resources.runtime}", "{log}"):
        assert key in prof["cluster-generic-submit-cmd"], key
    assert (GENERIC / prof["cluster-generic-status-cmd"]).exists()
    assert os.access(GENERIC / prof["cluster-generic-status-cmd"], os.X_OK)


def test_slurm_profile_dry_run_plans_with_the_rules_resources(tmp_path):
    pytest.importorskip("snakemake_executor_plugin_slurm", reason="install leakdem[cluster] for the SLURM plugin")
    wf = _workflow(tmp_path)
    prof = yaml.safe_load((SLURM / "config.yaml").read_text())
    assert prof["executor"] == "slurm"
    assert {"slurm_account", "slurm_partition"} <= set(prof["default-resources"])
    out = run_snakemake(wf, "-n", "--profile", "profiles/slurm").stdout
    assert job_counts(out)["case"] == 25
    assert "slurm_account=CHANGE_ME_account" in out
    # The paper's particle size asks for about a day per case, the default for minutes.
    paper = run_snakemake(wf, "-n", "--profile", "profiles/slurm", "--configfile", "config/paper.yaml").stdout
    default_rt = _case_runtimes(out)
    paper_rt = _case_runtimes(paper)
    assert max(default_rt) < 60 and 900 < min(paper_rt) < 48 * 60
    # Two threads for the cases: a shorter request (--cores: a dry run caps threads by it).
    two = run_snakemake(wf, "-n", "--cores", "4", "--profile", "profiles/slurm", "--configfile", "config/paper.yaml",
                        "--set-threads", "case=2").stdout
    assert max(_case_runtimes(two)) < 0.6 * min(paper_rt)


def _job_resources(out, rule):
    """``[{resource: value}]`` of every planned job of ``rule`` in a dry run's output."""
    found = re.findall(rf"^rule {rule}:\n(?:\s+(?!resources:).*\n)*?\s+resources: (.*)$", out, re.M)
    assert found, out[-2000:]
    return [dict(kv.split("=", 1) for kv in line.split(", ")) for line in found]


def _case_runtimes(out):
    return [int(r["runtime"]) for r in _job_resources(out, "case")]


def test_resources_follow_the_particle_count(workflow_copy):
    smoke = run_snakemake(workflow_copy, "-n", "--configfile", "config/smoke.yaml").stdout
    paper = run_snakemake(workflow_copy, "-n", "--configfile", "config/paper.yaml").stdout

    def bed(out):
        r = _job_resources(out, "bed")[0]
        return int(r["runtime"]), int(r["mem_mb"])
    assert bed(paper)[0] > 2 * bed(smoke)[0]
    assert bed(paper)[1] > bed(smoke)[1] >= 1000
    assert max(_case_runtimes(paper)) > 10 * max(_case_runtimes(smoke))
