"""The particle-size ladder: its plan, the time-law fit and the extrapolation to scale 1,
against synthetic runs whose exponent and limit are known."""
import math

import numpy as np
import pytest

import yaml
from snakemake.utils import validate

from conftest import REPO, job_counts, run_snakemake
from leakdem.errors import ConfigError
from leakdem.studies.ladder import (LadderConfig, extrapolate, fit_time_exponent, plan_anchor, plan_ladder,
                                   rung_stats, BEVERLOO_EXPONENT, MIN_RUN_S)


def _run(scale, alpha, rate=1000.0, jitter=1.0, jammed=False):
    """A run whose eroded mass and settlement grow linearly at a rate set by s^alpha."""
    t = np.linspace(0.0, 30.0 / scale ** alpha, 301)
    speed = rate * scale ** alpha * jitter
    mass = speed * t
    settle = 1e-3 * speed * t
    th = 15.0 / scale ** alpha / jitter
    return {"scale": float(scale), "jammed": jammed, "horizon_scaled": th, "horizon": th * scale ** 1.5,
            "t_end": float(t[-1]), "own": {"removed_mass": speed * th, "max_settlement": 1e-3 * speed * th},
            "curves": {"t": t, "removed_mass": mass, "max_settlement": settle}}


@pytest.mark.parametrize("alpha", [1.0, 1.5, 2.0])
def test_the_fit_recovers_the_exponent_of_synthetic_runs(alpha):
    runs = [_run(s, alpha, jitter=j) for s in (5.0, 4.0, 3.0, 2.0) for j in (0.95, 1.0, 1.05)]
    law = fit_time_exponent(runs)
    for q in ("removed_mass", "max_settlement", "horizon", "all"):
        a, se, n = law[q]
        assert a == pytest.approx(alpha, abs=0.02), q
        assert n >= 3


def test_a_jammed_run_is_left_out_of_the_fit():
    runs = [_run(s, 1.5) for s in (5.0, 3.0, 2.0)]
    runs.append(dict(_run(2.0, 0.2), jammed=True))  # would pull alpha far down
    assert fit_time_exponent(runs)["all"][0] == pytest.approx(1.5, abs=0.01)


def test_the_fit_separates_exponents_that_do_not_collapse():
    runs = [_run(s, 1.5) for s in (5.0, 3.0, 2.0)]
    for r in runs:  # settlement follows s^1.0 instead
        r["curves"]["max_settlement"] = 1e-3 * 1000.0 * r["scale"] ** 1.0 * r["curves"]["t"]
        r["own"]["max_settlement"] = float(np.interp(r["horizon_scaled"], r["curves"]["t"], r["curves"]["max_settlement"]))
    law = fit_time_exponent(runs)
    assert law["removed_mass"][0] == pytest.approx(1.5, abs=0.02)
    assert law["max_settlement"][0] == pytest.approx(1.0, abs=0.02)


def test_extrapolation_to_scale_one_is_exact_for_a_line_and_uses_the_finest_rungs():
    stats = {s: {"q": (2.0 + 0.5 * (s - 1.0), math.nan, 1)} for s in (5.0, 4.0, 3.0, 2.0)}
    stats[5.0] = {"q": (100.0, math.nan, 1)}  # a coarse rung off the line is not used
    e = extrapolate(stats, "q")
    assert e["rungs"] == [2.0, 3.0, 4.0]
    assert e["value"] == pytest.approx(2.0, abs=1e-12)
    assert e["slope"] == pytest.approx(0.5)


def test_the_extrapolation_carries_the_rungs_spread():
    # A perfect line through rungs of three runs each, 10 % range: the intercept's error is
    # the rung means' errors (5 % of the mean / sqrt 3) through the line, nothing from scatter.
    stats = {s: {"q": (2.0 + 0.5 * (s - 1.0), 0.1, 3)} for s in (4.0, 3.0, 2.0)}
    e = extrapolate(stats, "q")
    assert e["se"] == pytest.approx(0.0, abs=1e-9)
    s = np.array([2.0, 3.0, 4.0])
    sig = 0.05 * (2.0 + 0.5 * (s - 1.0)) / math.sqrt(3.0)
    A = np.stack([np.ones(3), s - 1.0], axis=1)
    want = math.sqrt(np.linalg.inv(A.T @ np.diag(1 / sig ** 2) @ A)[0, 0])
    assert e["u"] == pytest.approx(want, rel=1e-9)
    # a rung of one run borrows the others' spread; scatter about the line adds to u
    stats[2.0] = {"q": (2.0 + 0.5 * 1.0 + 0.2, math.nan, 1)}
    e2 = extrapolate(stats, "q")
    assert e2["se"] > 0 and e2["u"] > e2["se"]


def test_rung_statistics_leave_jammed_runs_out():
    runs = [_run(3.0, 1.5, jitter=j) for j in (0.9, 1.1)] + [dict(_run(3.0, 1.5, jitter=5.0), jammed=True)]
    for r in runs:
        r["own"].update({k: 1.0 for k in ("pit_width", "peak_szz", "shoulder_szz", "R_H", "R_V")})
    st = rung_stats(runs, "own")[3.0]
    assert st["removed_mass"][2] == 2
    m = np.mean([r["own"]["removed_mass"] for r in runs[:2]])
    assert st["removed_mass"][0] == pytest.approx(m)


def _config():
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    validate(cfg, str(REPO / "workflow/schemas/config.schema.yaml"))
    return cfg


def test_the_plan_gives_every_rung_its_packings_and_the_paper_duration():
    cfg = _config()
    lad = LadderConfig.from_dict({"particle_scale": [4, 3, 2], "replicates": 2, "rung_replicates": {"2": 1},
                                  "paper_duration": 20.0})
    plan = plan_ladder(cfg, lad)
    assert sorted(plan) == ["s2-r0", "s3-r0", "s3-r1", "s4-r0", "s4-r1"]
    from leakdem.config import RunConfig
    for v in plan.values():
        run = RunConfig.from_dict(v.config)
        # the paper duration, or the horizon's full smoothing window where that is longer
        assert run.duration() == pytest.approx(max(20.0 / v.value ** BEVERLOO_EXPONENT, MIN_RUN_S))
        assert v.config["bed"]["seed"] == cfg["bed"]["seed"] + v.replicate
        assert list(v.config["cases"]) == ["2"]


@pytest.mark.parametrize("data, key", [
    ({"particle_scale": [3, 2]}, "ladder.particle_scale"),
    ({"particle_scale": [3, 3, 2]}, "ladder.particle_scale"),
    ({"replicates": 0}, "ladder.replicates"),
    ({"rung_replicates": {"7": 1}}, "ladder.rung_replicates.7"),
    ({"paper_duration": 0.0}, "ladder.paper_duration"),
    ({"anchor_particle_scale": 0.0}, "ladder.anchor_particle_scale"),
    ({"anchor_paper_duration": -1.0}, "ladder.anchor_paper_duration"),
    ({"anchor_checkpoint_interval": "often"}, "ladder.anchor_checkpoint_interval"),
])
def test_bad_ladder_settings_are_refused_by_name(data, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        LadderConfig.from_dict(data)


def test_the_anchor_is_the_ladders_case_at_the_paper_disks_checkpointed_often():
    cfg = _config()
    lad = LadderConfig.from_dict({"anchor_particle_scale": 1.0, "anchor_paper_duration": 4.0,
                                  "anchor_checkpoint_interval": 0.25})
    (name, v), = plan_anchor(cfg, lad).items()
    from leakdem.config import RunConfig
    run = RunConfig.from_dict(v.config)
    assert name == "anchor-s1" and v.value == 1.0 and v.config["bed"]["seed"] == cfg["bed"]["seed"]
    assert run.duration() == pytest.approx(4.0) and run.leakage.checkpoint_interval == 0.25
    assert list(v.config["cases"]) == [lad.case]
    # the same run as the ladder's first packing would be at that scale, but for its length
    rung = plan_ladder(cfg, LadderConfig(particle_scale=[1.0, 2.0, 3.0]))["s1-r0"]
    assert {k: x for k, x in v.config.items() if k != "leakage"} == \
        {k: x for k, x in rung.config.items() if k != "leakage"}


def test_the_anchor_target_runs_its_own_bed_and_case_after_the_ladder(workflow_copy):
    counts = job_counts(run_snakemake(workflow_copy, "-n", "anchor", "--quiet", "rules").stdout)
    # the rungs' own runs (5 and 4 with five packings, 2.5 with three) and the anchor
    assert counts["anchor"] == 1 and counts["ladder_case"] == 14 and counts["ladder_bed"] == 14


def test_a_dry_case_cannot_be_laddered():
    with pytest.raises(ConfigError, match="ladder.case"):
        plan_ladder(_config(), LadderConfig(case="4"))


def test_power_time_scaling_divides_by_the_configured_exponent():
    from leakdem.config import RunConfig
    cfg = _config()
    cfg["leakage"] = dict(cfg["leakage"], time_scaling="power", time_exponent=1.2, duration=10.0)
    assert RunConfig.from_dict(cfg).duration() == pytest.approx(10.0 / 3.0 ** 1.2)


def test_the_ladder_target_plans_its_own_runs_and_reuses_the_profiles(workflow_copy):
    out = run_snakemake(workflow_copy, "-n", "ladder", "--quiet", "rules").stdout
    counts = job_counts(out)
    # scales 5 and 4 with five packings, 2.5 with three; scale 3 is the default run's case 2
    assert counts["ladder_case"] == 13
    assert counts["ladder_bed"] == 13
    assert counts["case"] == 5
    assert counts["ladder"] == 1


def test_the_fine_profile_is_the_default_at_the_ladders_scale_2(workflow_copy):
    fine = yaml.safe_load((REPO / "config" / "fine.yaml").read_text())
    default = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    assert fine["particles"]["particle_scale"] == 2.0 and fine["profile"] == "fine"
    for key in ("profile", "description", "particles"):
        fine.pop(key), default.pop(key)
    # the realisations beyond the first run longer: the horizon is later at scale 2
    assert fine["leakage"].pop("replicate_duration") > default["leakage"].pop("replicate_duration")
    assert fine == default  # nothing else differs
    counts = job_counts(run_snakemake(workflow_copy, "-n", "--configfile", "config/fine.yaml", "--quiet",
                                      "rules").stdout)
    assert counts["case"] == 25 and counts["bed"] == 1 and counts["bed_replicate"] == 4
