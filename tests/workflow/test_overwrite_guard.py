"""A finished run is never replaced by accident (leakdem.profiles).

A profile file without ``profile:``, or whose settings differ from the artefacts already
in its folder, is refused before any job is planned; ``--config overwrite=true`` asks
for the replacement."""
from __future__ import annotations

import os
import stat

import pytest
import yaml

from conftest import job_counts, run_snakemake
from leakdem.errors import ConfigError
from leakdem.profiles import check_results_folder, is_dry_run, require_profile_name, settings_differences


def _write(cwd, name, cfg):
    (cwd / "config" / name).write_text(yaml.safe_dump(cfg))
    return f"config/{name}"


def test_sweep_only_file_is_refused_and_plans_nothing(workflow_copy):
    prof = _write(workflow_copy, "my-sweep.yaml", {"sweep": {"defect_widths": [0.13, 0.2], "gwls": [3.0]}})
    proc = run_snakemake(workflow_copy, "-n", "sweep", "--configfile", prof, check=False)
    assert proc.returncode != 0
    err = proc.stdout + proc.stderr
    assert "profile" in err and "my-sweep.yaml" in err and "results/default" in err
    assert not (workflow_copy / "results").exists()   # nothing recorded, nothing planned


def test_documented_sweep_profile_plans_its_own_folder(workflow_copy):
    # The README's recipe: a copy of config/config.yaml with its own name and a sweep.
    cfg = yaml.safe_load((workflow_copy / "config/config.yaml").read_text())
    cfg["profile"] = "my-sweep"
    cfg["sweep"] = {"defect_widths": [0.13, 0.2], "gwls": [3.0, 4.0]}
    prof = _write(workflow_copy, "my-sweep.yaml", cfg)
    out = run_snakemake(workflow_copy, "-n", "sweep", "--configfile", prof).stdout
    assert "results/my-sweep/cases/W0.2_gwl3_r0.h5" in out and "results/default" not in out
    # A dry run records nothing: no effective config, no convergence configs.
    assert not (workflow_copy / "results").exists()


def test_changed_settings_refused_beside_finished_artefacts(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    run_snakemake(cwd, "-j2", env=env)
    record = (cwd / "results/default/config.yaml").read_text()
    cfg = yaml.safe_load((cwd / "config/config.yaml").read_text())
    cfg["particles"]["particle_scale"] = 5.0
    changed = _write(cwd, "changed.yaml", cfg)
    for args in (("-n",), ("-j2",)):
        proc = run_snakemake(cwd, *args, "--configfile", changed, env=env, check=False)
        err = proc.stdout + proc.stderr
        assert proc.returncode != 0, args
        assert "particles.particle_scale: 3.0 -> 5.0" in err and "overwrite=true" in err
    assert (cwd / "results/default/config.yaml").read_text() == record
    # Asked for: planned (a dry run still records nothing), then run.
    plan = job_counts(run_snakemake(cwd, "-n", "--configfile", changed, "--config", "overwrite=true",
                                    env=env).stdout)
    assert plan["bed"] == 1 and plan["case"] == 25
    assert (cwd / "results/default/config.yaml").read_text() == record
    run_snakemake(cwd, "-j2", "--configfile", changed, "--config", "overwrite=true", env=env)
    new = yaml.safe_load((cwd / "results/default/config.yaml").read_text())
    assert new["particles"]["particle_scale"] == 5.0 and "overwrite" not in new
    # The same settings again: no refusal, nothing to do.
    assert job_counts(run_snakemake(cwd, "-n", "--configfile", changed, env=env).stdout) == {}


def test_threads_and_description_are_not_settings(workflow_copy, fake_cli_env):
    cwd, env = workflow_copy, fake_cli_env
    run_snakemake(cwd, "-j2", env=env)
    out = run_snakemake(cwd, "-n", "--config", "description=other words", env=env).stdout
    assert job_counts(out) == {}


def test_guard_functions():
    with pytest.raises(ConfigError, match="profile"):
        require_profile_name({"sweep": {}}, "x.yaml")
    require_profile_name({"profile": "a"}, "x.yaml")
    d = settings_differences({"a": {"b": 1, "c": 2}, "dem": {"threads": 1}},
                             {"a": {"b": 1, "c": 3}, "dem": {"threads": 2}, "overwrite": True})
    assert d == [("a.c", 2, 3)]
    assert is_dry_run(["snakemake", "-n"]) and is_dry_run(["snakemake", "-j2", "-np"])
    assert is_dry_run(["snakemake", "--dry-run"]) and not is_dry_run(["snakemake", "-j2", "-p"])


def test_guard_passes_an_empty_or_unrecorded_folder(tmp_path):
    check_results_folder({"profile": "x"}, tmp_path / "none")
    (tmp_path / "config.yaml").write_text("profile: x\nparticles: {particle_scale: 3}\n")
    check_results_folder({"profile": "x", "particles": {"particle_scale": 5}}, tmp_path)  # no artefact yet
    (tmp_path / "bed.h5").write_text("")
    with pytest.raises(ConfigError, match="particle_scale"):
        check_results_folder({"profile": "x", "particles": {"particle_scale": 5}}, tmp_path)
    check_results_folder({"profile": "x", "particles": {"particle_scale": 5}, "overwrite": True}, tmp_path)


def test_artefacts_honour_the_umask(tmp_path):
    from leakdem.io import atomic_h5
    old = os.umask(0o027)
    try:
        with atomic_h5(tmp_path / "a.h5") as f:
            f.attrs["kind"] = "x"
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.h5").stat().st_mode) == 0o640


def test_a_key_added_later_with_its_default_is_not_a_change():
    # A record written before a key existed lacks it; the key at its default keeps the
    # earlier behaviour, so the finished run is not refused. Any other value is a change.
    old = {"geometry": {"pipe_diameter": 1.0}}
    defaults = {"geometry.pipe_wall_thickness": 0.0}
    same = {"geometry": {"pipe_diameter": 1.0, "pipe_wall_thickness": 0.0}}
    assert settings_differences(old, same, defaults=defaults) == []
    thick = {"geometry": {"pipe_diameter": 1.0, "pipe_wall_thickness": 0.1}}
    assert settings_differences(old, thick, defaults=defaults) == [("geometry.pipe_wall_thickness", "<absent>", 0.1)]
    # Without the defaults the added key counts, as before.
    assert settings_differences(old, same) == [("geometry.pipe_wall_thickness", "<absent>", 0.0)]


def test_a_removed_key_recorded_with_the_behaviour_kept_is_not_a_change():
    # Sleeping bodies were removed; the engine runs what sleep off ran. A record with sleep
    # off (its thresholds then did nothing) is accepted; one with sleep on ran something
    # this version cannot, and is a change.
    new = {"dem": {"timestep_safety": 0.8}, "convergence": {"replicates": 4}}
    off = {"dem": {"timestep_safety": 0.8, "sleep": False, "sleep_displacement": 0.001, "sleep_force": 0.05,
                   "sleep_dwell": 0.05}, "convergence": {"replicates": 4, "sleep_factor": [0.0, 1.0, 2.0]}}
    assert settings_differences(off, new) == []
    on = {"dem": dict(off["dem"], sleep=True), "convergence": off["convergence"]}
    assert settings_differences(on, new) == [("dem.sleep", True, "<absent>")]


@pytest.mark.parametrize("section,key,value", [("dem", "sleep", False), ("dem", "sleep_force", 0.05),
                                               ("convergence", "sleep_factor", [0.0, 1.0])])
def test_a_removed_key_is_refused_by_name_with_its_reason(section, key, value):
    from leakdem.config import RunConfig, refuse_retired_keys
    raw = {section: {key: value}}
    with pytest.raises(ConfigError) as exc:
        refuse_retired_keys(raw)
    assert f"{section}.{key}" in str(exc.value) and "removed" in str(exc.value)
    if section == "dem":
        with pytest.raises(ConfigError, match=rf"{section}\.{key}.*removed"):
            RunConfig.from_dict(raw)
    refuse_retired_keys({"dem": {"timestep_safety": 0.5}})  # a current key passes


def test_the_workflow_refuses_a_removed_key_before_planning(workflow_copy):
    cfg = yaml.safe_load((workflow_copy / "config/config.yaml").read_text())
    cfg.setdefault("dem", {})["sleep"] = False
    path = _write(workflow_copy, "old.yaml", cfg)
    proc = run_snakemake(workflow_copy, "-n", "--configfile", path, check=False)
    assert proc.returncode != 0
    assert "dem.sleep" in proc.stdout + proc.stderr and "removed" in proc.stdout + proc.stderr
