"""The speed/accuracy study: its plan, its arithmetic and its workflow target."""
from __future__ import annotations

import copy
import math

import h5py
import numpy as np
import pytest
import yaml
from snakemake.utils import validate

from conftest import REPO, job_counts, run_snakemake
from leakdem.errors import ConfigError
from leakdem.studies.convergence import (METRICS, RESULTS, ConvergenceConfig, _rel, plan_variants,
                                        read_run, recommend, summarise, write_outputs)

SCHEMA = str(REPO / "workflow/schemas/config.schema.yaml")


def _profile(name="config.yaml"):
    cfg = yaml.safe_load((REPO / "config" / name).read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    validate(cfg, SCHEMA)
    return cfg


# ------------------------------------------------------------------ config and plan
@pytest.mark.parametrize("key,value,fragment", [
    ("particle_scale", [3.0], "at least two"),
    ("particle_scale", [3.0, -1.0], "> 0"),
    ("timestep_safety", [0.5, 1.2], "(0, 1]"),
    ("coupling_interval", [100, 2.5], "whole numbers"),
    ("coupling_interval", [100, 0], "whole numbers"),
    ("mesh_factor", [1.0, 1.0], "distinct"),
    ("stress_cell", "0.4", "list"),
    ("replicates", 1, "at least 2"),
    ("tolerance", 1.5, "(0, 1)"),
    ("steps", 3, "one of the keys"),
])
def test_bad_study_settings_are_refused_by_name(key, value, fragment):
    with pytest.raises(ConfigError) as exc:
        ConvergenceConfig.from_dict({key: value})
    assert f"convergence.{key}" in str(exc.value) and fragment in str(exc.value)


def test_plan_varies_one_knob_at_a_time_and_shares_the_baseline():
    cfg = _profile()
    conv = ConvergenceConfig.from_dict(cfg["convergence"])
    plan = plan_variants(cfg, conv)
    # The profile's own values (scale 3, safety 0.8, interval 100, factor 1, kernel 8 d, cell 0.4)
    # are the baseline; the profile's kernel porosity brings the kernel-width knob.
    assert set(plan) == {"base", "particle_scale-5", "particle_scale-4", "particle_scale-2.5",
                         "kernel_diameters-2", "kernel_diameters-4", "timestep_safety-0.5",
                         "timestep_safety-0.3", "coupling_interval-400", "coupling_interval-25",
                         "mesh_factor-0.5", "mesh_factor-0.25", "stress_cell-0.2",
                         "replicate-1", "replicate-2", "replicate-3"}
    base = plan["base"].config
    assert list(base["cases"]) == ["2"]
    for name, v in plan.items():
        diff = {(s, k) for s in ("particles", "dem", "seepage", "leakage")
                for k in base[s] if v.config[s][k] != base[s][k]}
        want = {"base": set(), "replicate": set(),
                "particle_scale": {("particles", "particle_scale")},
                "timestep_safety": {("dem", "timestep_safety")},
                "coupling_interval": {("seepage", "coupling_interval")},
                "mesh_factor": {("seepage", "cell_far_diameters"), ("seepage", "cell_defect_diameters")},
                "kernel_diameters": {("seepage", "kernel_diameters")},
                "stress_cell": {("leakage", "stress_cell")}}[v.knob]
        assert diff == want, name
        # Replicates are independent packings: their own bed, of the next seeds.
        assert v.own_bed == (v.knob in ("particle_scale", "replicate"))
    m = plan["mesh_factor-0.5"].config["seepage"]
    assert m["cell_far_diameters"] == pytest.approx(0.5 * base["seepage"]["cell_far_diameters"])
    assert plan["replicate-2"].config["bed"]["seed"] == base["bed"]["seed"] + 2
    assert plan["replicate-2"].settings != plan["base"].settings
    assert len({v.settings for v in plan.values()}) == len(plan)


def test_an_empty_list_leaves_a_knob_out_of_the_study(tmp_path):
    # A study of one knob: the timestep against the replicates, nothing else.
    cfg = _profile()
    conv = ConvergenceConfig.from_dict(dict(cfg["convergence"], particle_scale=[], coupling_interval=[],
                                            mesh_factor=[], kernel_diameters=[], stress_cell=[]))
    plan = plan_variants(cfg, conv)
    assert set(plan) == {"base", "timestep_safety-0.5", "timestep_safety-0.3", "replicate-1", "replicate-2",
                         "replicate-3"}
    runs = {n: read_run(_artefact(tmp_path / f"{n}.h5", {m: 1.0 for m in METRICS}, 100.0, 1e9)) for n in plan}
    rows, _ = summarise(plan, runs, conv)
    assert {r["knob"] for r in rows} == {"timestep_safety", "replicate"}


def test_kernel_width_is_a_knob_of_the_kernel_porosity_only():
    # With the centre binning the kernel width changes nothing and is not run; with the
    # kernel porosity it is a knob, and the mesh runs keep the kernel width fixed.
    cfg = _profile()
    cfg["seepage"] = dict(cfg["seepage"], porosity_method="centre")
    conv = ConvergenceConfig.from_dict(dict(cfg["convergence"], kernel_diameters=[2.0, 4.0, 8.0]))
    assert not any(v.knob == "kernel_diameters" for v in plan_variants(cfg, conv).values())
    cfg["seepage"] = dict(cfg["seepage"], porosity_method="kernel", kernel_diameters=4.0)
    plan = plan_variants(cfg, conv)
    assert {n for n, v in plan.items() if v.knob == "kernel_diameters"} == \
        {"kernel_diameters-2", "kernel_diameters-8"}
    base = plan["base"].config["seepage"]
    k = plan["kernel_diameters-8"].config["seepage"]
    assert {key for key in base if k[key] != base[key]} == {"kernel_diameters"}
    assert k["kernel_diameters"] == 8.0
    for name in ("mesh_factor-0.5", "mesh_factor-0.25"):
        assert plan[name].config["seepage"]["kernel_diameters"] == 4.0
        assert plan[name].config["seepage"]["porosity_method"] == "kernel"


def test_plan_refuses_a_dry_or_unknown_case():
    cfg = _profile()
    with pytest.raises(ConfigError, match="convergence.case"):
        plan_variants(cfg, ConvergenceConfig(case="4"))  # gwl 0: nothing to couple
    with pytest.raises(ConfigError, match="convergence.case"):
        plan_variants(cfg, ConvergenceConfig(case="7"))


# ------------------------------------------------------------------ arithmetic
def _artefact(path, values, wall, psteps):
    with h5py.File(path, "w") as f:
        f.attrs["kind"] = "leakdem-case"
        f.attrs["wall_seconds"] = wall
        f.attrs["particle_steps"] = psteps
        f.attrs["peak_rss_mb"] = 200.0
        for k in ("steps", "dt", "duration", "n_particles_initial"):
            f.attrs[k] = 1.0
        s = f.create_group("series")
        for m, (name, _, _) in METRICS.items():
            s[name] = np.array([0.0, 0.5 * values[m], values[m]])
    return path


def test_deviations_noise_floor_and_recommendation(tmp_path):
    cfg = _profile()
    conv = ConvergenceConfig(particle_scale=(4.0, 3.0, 2.0), timestep_safety=(0.8, 0.4),
                             coupling_interval=(100, 25), mesh_factor=(1.0, 0.5), stress_cell=(0.4, 0.2),
                             replicates=3, tolerance=0.1)
    plan = plan_variants(cfg, conv)
    truth = {m: 1.0 for m in METRICS}
    # Particle scale: the finest run (2) is the truth, scale 3 (the baseline) is 5 % off in
    # settlement, scale 4 25 % off. Every other knob agrees with the baseline.
    special = {"particle_scale-2": {"max_settlement": 1.0 / 1.05},
               "particle_scale-4": {"max_settlement": 1.25 / 1.05},
               "replicate-1": {"removed_mass": 1.02, "R_V": 1.3}, "replicate-2": {"removed_mass": 0.98, "R_V": 0.8},
               # R_V differs by 50 % between realisations: 40 % off is not a verdict on the knob.
               "coupling_interval-25": {"R_V": 1.4}}
    costs = {"particle_scale-4": 10.0, "particle_scale-2": 1000.0}
    runs = {}
    for name in plan:
        vals = dict(truth, **special.get(name, {}))
        runs[name] = read_run(_artefact(tmp_path / f"{name}.h5", vals, costs.get(name, 100.0), 1e9))
    rows, noise = summarise(plan, runs, conv)
    assert noise["removed_mass"] == pytest.approx(0.04)  # (1.02 - 0.98) / 1.0
    assert noise["max_settlement"] == 0.0
    ps = {r["run"]: r for r in rows if r["knob"] == "particle_scale"}
    assert ps["particle_scale-2"]["reference"] == "particle_scale-2"
    assert ps["base"]["dev_max_settlement"] == pytest.approx(0.05)
    assert ps["particle_scale-4"]["dev_max_settlement"] == pytest.approx(0.25)
    assert ps["base"]["is_default"] and not ps["particle_scale-4"]["is_default"]
    out = write_outputs(plan, runs, conv, tmp_path / "out", profile="default")
    rec = out["recommendation"]
    assert rec["particle_scale"]["value"] == 3.0  # cheapest within 10 %: scale 4 is 25 % off
    assert rec["particle_scale"]["failing"] == {"particle_scale-4": ["max_settlement"]}
    assert rec["particle_scale"]["per_result"]["max_settlement"] == 3.0
    assert rec["particle_scale"]["per_result"]["removed_mass"] == 4.0  # scale 4 is exact there
    assert rec["coupling_interval"]["value"] == 100  # equal results and cost: the coarser value
    assert noise["R_V"] == pytest.approx(0.5 / (3.1 / 3)) and rec["coupling_interval"]["failing"] == {}
    for f in ("convergence.csv", "convergence.md", "convergence.png"):
        assert (tmp_path / "out" / f).stat().st_size > 0
    md = (tmp_path / "out" / "convergence.md").read_text()
    assert "25.0 %" in md and "(profile)" in md


def test_a_run_that_loses_a_result_its_reference_has_is_outside_the_tolerance():
    # A coarse coupling interval found no calibrated horizon where the finest has one:
    # that result is lost, not within the tolerance.
    assert _rel(math.nan, 3.54) == math.inf
    assert math.isnan(_rel(math.nan, math.nan)) and math.isnan(_rel(3.5, math.nan))
    rows = []
    for run, value, cpu, horizon in (("base", 25.0, 340.0, 3.54), ("coupling_interval-400", 400.0, 250.0, math.nan)):
        row = {"knob": "coupling_interval", "value": value, "run": run, "cpu_seconds": cpu, "wall_seconds": cpu}
        row.update({f"dev_{m}": 0.0 for m in RESULTS})
        row["dev_horizon_s"] = _rel(horizon, 3.54)
        rows.append(row)
    rec = recommend(rows, {m: 0.0 for m in RESULTS}, ConvergenceConfig(tolerance=0.1))["coupling_interval"]
    assert rec["value"] == 25.0
    assert rec["failing"] == {"coupling_interval-400": ["horizon_s"]}
    assert rec["per_result"]["horizon_s"] == 25.0 and rec["per_result"]["removed_mass"] == 400.0


def test_read_run_takes_cpu_seconds_from_the_snakemake_benchmark(tmp_path):
    art = _artefact(tmp_path / "a.h5", {m: 1.0 for m in METRICS}, 120.0, 5e8)
    tsv = tmp_path / "case_a.tsv"
    tsv.write_text("s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
                   "120.5\t0:02:00\t250.0\t600.0\t100.0\t150.0\t0.0\t10.0\t60.0\t95.25\n")
    r = read_run(art, tsv)
    assert r["cpu_seconds"] == 95.25 and r["wall_seconds"] == 120.0 and r["particle_steps"] == 5e8
    assert math.isnan(read_run(art)["cpu_seconds"])


def test_read_run_refuses_a_foreign_file(tmp_path):
    p = tmp_path / "x.h5"
    with h5py.File(p, "w") as f:
        f.attrs["kind"] = "leakdem-bed"
    with pytest.raises(ConfigError, match="case artefact"):
        read_run(p)


# ------------------------------------------------------------------ workflow target
def test_convergence_target_plans_every_run(workflow_copy):
    out = run_snakemake(workflow_copy, "-n", "convergence", "--quiet", "rules").stdout
    counts = job_counts(out)
    # 14 + kernel widths 2 and 4 (8 is the profile's)
    assert counts["convergence_case"] == 16
    assert counts["convergence_bed"] == 6  # particle scale 5, 4 and 2.5; the three replicates' packings
    assert counts["convergence"] == 1
    # A dry run writes no config; the run itself (here the variant's summary, -S) does.
    assert not (workflow_copy / "results").exists()
    run_snakemake(workflow_copy, "-S", "convergence", "--quiet")
    cfg = yaml.safe_load((workflow_copy / "results/default/convergence/configs/mesh_factor-0.5.yaml").read_text())
    assert cfg["seepage"]["cell_far_diameters"] == pytest.approx(0.5 * 6.67)
    # Half of each run's own leakage duration: 62.5 s of paper steps / 3^1.5 at scale 3,
    # / 5^1.5 at scale 5 (Beverloo time scaling), written before the time scaling.
    from leakdem.config import RunConfig
    for name, scale in (("base", 3.0), ("particle_scale-5", 5.0)):
        c = yaml.safe_load((workflow_copy / f"results/default/convergence/configs/{name}.yaml").read_text())
        run = RunConfig.from_dict(c)
        assert run.scene.particles.particle_scale == scale
        assert run.duration() == pytest.approx(0.5 * 62.5 / scale ** 1.5, rel=0.02)


def test_default_target_does_not_include_the_study(workflow_copy):
    out = run_snakemake(workflow_copy, "-n", "--quiet", "rules").stdout
    assert "convergence" not in job_counts(out)


def test_jammed_replicate_is_reported_and_kept_out_of_the_noise_floor(tmp_path):
    cfg = _profile()
    conv = ConvergenceConfig(particle_scale=(4.0, 3.0), timestep_safety=(0.8, 0.4), coupling_interval=(100, 25),
                             mesh_factor=(1.0, 0.5), stress_cell=(0.4, 0.2), replicates=4, tolerance=0.1)
    plan = plan_variants(cfg, conv)
    runs = {}
    for name in plan:
        vals = {m: 1.0 for m in METRICS}
        if name == "replicate-1":
            vals["removed_mass"] = 1.04
        if name == "replicate-2":
            vals = {m: 0.01 for m in METRICS}  # nothing eroded: the opening arched at once
        runs[name] = read_run(_artefact(tmp_path / f"{name}.h5", vals, 100.0, 1e9))
    runs["replicate-2"]["jammed"] = True
    rows, noise = summarise(plan, runs, conv)
    assert noise["removed_mass"] == pytest.approx(0.04 / (3.04 / 3))  # the three flowing realisations
    write_outputs(plan, runs, conv, tmp_path / "out")
    md = (tmp_path / "out" / "convergence.md").read_text()
    assert "jammed at once: replicate-2" in md and "(jammed)" in md


def test_duration_fraction_is_validated():
    with pytest.raises(ConfigError, match="convergence.duration_fraction"):
        ConvergenceConfig(duration_fraction=0.0)
    with pytest.raises(ConfigError, match="convergence.duration_fraction"):
        ConvergenceConfig(duration_fraction=1.5)


def test_runs_are_read_at_the_base_runs_calibrated_horizon(tmp_path):
    import fabricate
    from leakdem.studies.convergence import study_horizon
    p = fabricate.make_case(tmp_path / "base.h5", "2", 0.15, 4.0, gwl_max=4.0)
    t_h = study_horizon(p)
    assert t_h == pytest.approx(0.7 * 1.5, rel=0.08)      # the synthetic baseline's 13.2 % fall
    at, end = read_run(p, t=t_h), read_run(p)
    with h5py.File(p) as f:
        t, S = f["series/t"][()], f["series/max_settlement"][()]
    assert at["max_settlement"] == pytest.approx(np.interp(t_h, t, S))
    assert end["max_settlement"] == pytest.approx(S[-1]) and at["max_settlement"] < end["max_settlement"]
    assert at["t_eval"] == pytest.approx(t_h)


def test_a_run_cut_at_half_length_finds_the_whole_runs_horizon():
    # The study's half-length runs follow the same trajectory as the whole run on the same
    # packing; with the same 1 s window (runs of 3 s or more) they find the same horizon.
    from leakdem.report.horizon import calibrated_time, smoothing_window
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 12.0 + 1e-9, 0.1)
    peak = 70e3 + 12e3 * np.exp(-((t - 0.8) / 0.4) ** 2) - 1.5e3 * np.clip(t - 1.0, 0, None) + rng.normal(0, 800, t.size)
    half = t <= 6.0
    assert smoothing_window(t) == smoothing_window(t[half]) == 1.0
    assert smoothing_window(t[t <= 1.5]) == pytest.approx(0.15)  # a short (smoke) run: a tenth of it
    full = calibrated_time(t, peak)
    assert math.isfinite(full) and full < 5.0
    assert calibrated_time(t[half], peak[half]) == full
