"""The change ladder: its plan, its line to scale 1, its rows and how the claims read them."""
import math

import numpy as np
import pytest
import yaml
from snakemake.utils import validate

from conftest import REPO, job_counts, run_snakemake
from leakdem.errors import ConfigError
from leakdem.studies.change_ladder import claim_pairs, extrapolate_change, summarise
from leakdem.report.claims.ensemble import judge_trend, Ensemble
from leakdem.report.claims.uncertainty import Discretisation
from leakdem.studies.ladder import MIN_RUN_S, LadderConfig, plan_change_ladder, plan_ladder


def _config():
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    validate(cfg, str(REPO / "workflow/schemas/config.schema.yaml"))
    return cfg


def test_a_line_in_s_is_carried_to_scale_one_exactly_and_its_slope_is_seen():
    pts = [(s, 1.2 + 0.05 * (s - 1.0), 0.002) for s in (5.0, 4.0, 3.0, 2.5)]
    e = extrapolate_change(pts)
    # the finest three rungs, the intercept and slope of the line, a slope far beyond its error
    assert e["rungs"] == [2.5, 3.0, 4.0]
    assert e["value"] == pytest.approx(1.2, abs=1e-9) and e["slope"] == pytest.approx(0.05, abs=1e-9)
    assert e["moves"] is True and e["u"] == pytest.approx(e["u"]) and e["u"] > 0


def test_a_flat_ratio_within_its_errors_does_not_move_with_the_scale():
    pts = [(5.0, 1.30, 0.05), (4.0, 1.26, 0.05), (3.0, 1.31, 0.05)]
    e = extrapolate_change(pts)
    assert e["moves"] is False
    # the intercept's error is at least the rung means' propagated error
    assert e["u"] >= 0.05


def test_the_error_at_the_profile_is_its_rungs_deviation_from_the_line_at_one():
    # ratios per packing on a line 1.2 + 0.05 (s - 1) with a symmetric spread
    by_rung = {s: {"t": 1.0, "jams": {}, "changes": {("A", "B", "max_settlement"):
                                                      1.2 + 0.05 * (s - 1.0) + np.array([-0.01, 0.0, 0.01])}}
               for s in (5.0, 4.0, 3.0)}
    d = summarise(by_rung, 3.0)[("A", "B", "max_settlement")]
    assert d["profile"] == pytest.approx(1.3)
    assert d["extrapolated"]["value"] == pytest.approx(1.2)
    assert d["rel_error"] == pytest.approx(0.1 / 1.3)
    assert d["rungs"][5.0][2] == 3


def test_the_pairs_are_the_ones_the_claims_compare():
    pairs = {(a, b) for a, b, _ in claim_pairs(_config()["cases"], "2")}
    # C7/C9: 17 over 13 cm; C11/C13: GWL 4 over 0 and over 3; C12: GWL 3 and 0 over 4
    assert pairs == {("3", "1"), ("2", "4"), ("2", "5"), ("5", "2"), ("4", "2")}


def test_the_plan_runs_each_case_on_the_ladders_packings_and_beds_as_long_as_its_runs():
    cfg = _config()
    lad = LadderConfig.from_dict(cfg["ladder"])
    ladder = plan_ladder(cfg, lad)
    plan = plan_change_ladder(cfg, lad)
    assert len(plan) == len(lad.change_cases) * sum(lad.packings(s) for s in lad.change_particle_scale)
    for name, (v, case, bed) in plan.items():
        twin = ladder[bed]
        assert list(v.config["cases"]) == [case] and case != lad.case
        assert v.config["bed"] == twin.config["bed"] and v.config["particles"] == twin.config["particles"]
        assert v.config["leakage"]["duration"] == twin.config["leakage"]["duration"]
    # the coarse rungs run at least the horizon's full smoothing window
    from leakdem.config import RunConfig
    assert RunConfig.from_dict(plan["c1-s5-r0"][0].config).duration() == pytest.approx(MIN_RUN_S)


@pytest.mark.parametrize("data, key", [
    ({"change_cases": ["2"]}, "ladder.change_cases"),
    ({"change_cases": ["1"], "change_particle_scale": [7.0, 5.0]}, "ladder.change_particle_scale"),
    ({"change_cases": ["1"], "change_particle_scale": [5.0]}, "ladder.change_particle_scale"),
])
def test_bad_change_ladder_settings_are_refused_by_name(data, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        LadderConfig.from_dict(data)


def test_a_pairs_own_row_is_read_before_a_row_for_every_pair(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("quantity,rel_error,source\nchange:max_settlement,0.2,all\n"
                 "change:max_settlement:W0.17_gwl4/W0.13_gwl4,0.05,own\n")
    d = Discretisation.from_csv(p)
    assert d.change("max_settlement", "W0.17_gwl4", "W0.13_gwl4") == 0.05
    assert d.change("max_settlement", "W0.15_gwl4", "W0.15_gwl0") == 0.2
    assert d.change("R_V", "W0.15_gwl4", "W0.15_gwl0") is None
    bad = tmp_path / "bad.csv"
    bad.write_text("quantity,rel_error,source\nchange:max_settlement:W0.17,0.05,x\n")
    with pytest.raises(ConfigError, match="quantity"):
        Discretisation.from_csv(bad)


def test_two_tables_are_read_as_one_and_named(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("quantity,rel_error,source\nmax_settlement,0.3,ladder\n")
    b.write_text("quantity,rel_error,source\nchange:max_settlement:W0.17_gwl4/W0.13_gwl4,0.05,change ladder\n")
    d = Discretisation.from_csvs([a, b])
    assert d.get("max_settlement") == 0.3 and d.change("max_settlement", "W0.17_gwl4", "W0.13_gwl4") == 0.05
    assert "a.csv" in d.shown() and "b.csv" in d.shown()


def test_a_changes_own_error_decides_where_the_borrowed_one_could_not():
    # +40 % on five packings, sd 10 %: with the baseline's 31.6 % on (1 + r) the CI holds 0;
    # with a measured 5 % it excludes 0 and the paper's +32 % is inside the PI
    ens = Ensemble(np.array([0.30, 0.35, 0.40, 0.45, 0.50]))
    assert judge_trend(ens, 0.32, 0.316).verdict == "not measurable"
    assert judge_trend(ens, 0.32, 0.05).verdict == "reproduced"


def test_the_change_ladder_target_runs_the_other_cases_beside_the_ladders(workflow_copy):
    counts = job_counts(run_snakemake(workflow_copy, "-n", "change_ladder", "--quiet", "rules").stdout)
    cfg = _config()
    lad = LadderConfig.from_dict(cfg["ladder"])
    own = [s for s in lad.change_particle_scale if not math.isclose(s, cfg["particles"]["particle_scale"])]
    per_rung = sum(lad.packings(s) for s in own)
    # the ladder's runs and beds at the rungs other than the profile's, each case there, and
    # the profile's own five cases on its five packings at its scale
    assert counts["ladder_bed"] == per_rung
    assert counts["ladder_case"] == per_rung * (1 + len(lad.change_cases))
    assert counts["case"] == 25 and counts["change_ladder"] == 1


def _fabricated_rungs(root, drift_case3=0.0):
    """Synthetic artefacts of cases 1-5 on three packings at scales 5, 4 and 3; case 3's
    every intensity drifts by ``drift_case3`` x (s - 1), the others do not move with s."""
    from fabricate import make_case
    cases = {"1": (0.13, 4.0), "2": (0.15, 4.0), "3": (0.17, 4.0), "4": (0.15, 0.0), "5": (0.15, 3.0)}
    runs = []
    for s in (5.0, 4.0, 3.0):
        for k, jit in enumerate((0.0, 0.02, -0.02)):
            for c, (W, gwl) in cases.items():
                name = f"s{s:g}-r{k}" if c == "2" else f"c{c}-s{s:g}-r{k}"
                path = root / f"{name}.h5"
                j = (1 + jit) * (1 + 0.01 * ((k + int(c)) % 3 - 1)) * (1 + (drift_case3 * (s - 1) if c == "3" else 0))
                make_case(path, c, W, gwl, gwl_max=4.0, seed=k + 1, jitter=j - 1)
                runs.append(f"--run={name}={path}")
    return runs


def _disc_rows(path):
    import csv
    with open(path, newline="") as f:
        return {r["quantity"]: float(r["rel_error"]) for r in csv.DictReader(f)}


@pytest.mark.parametrize("drift", [0.0, 0.05])
def test_the_change_ladder_measures_a_ratio_that_moves_with_the_scale_and_none_that_does_not(tmp_path, drift):
    from leakdem.cli import main
    runs = _fabricated_rungs(tmp_path, drift)
    out = tmp_path / "out"
    cfg = tmp_path / "config.yaml"  # the effective config, as the workflow writes it
    cfg.write_text(yaml.safe_dump(_config()))
    assert main(["change-ladder", "--config", str(cfg), *runs, "--out-dir", str(out)]) == 0
    rows = _disc_rows(out / "change_discretisation.csv")
    # cases are named as their artefacts record them: the synthetic box holds the 4 m water
    # table at 0.8 m, and the claims look a pair up by what the artefacts say
    w_pair = "change:max_settlement:W0.17_gwl0.8/W0.13_gwl0.8"
    g_pair = "change:max_settlement:W0.15_gwl0.8/W0.15_gwl0"
    # a ratio that does not move with s has no error; case 3's drift, linear in s, is
    # carried to 1 exactly: rho_3 / rho_1 = 1 + 2 drift
    assert rows[g_pair] == pytest.approx(0.0, abs=1e-6)
    assert rows[w_pair] == pytest.approx(2 * drift / (1 + 2 * drift), abs=1e-6)
    md = (out / "change_ladder.md").read_text()
    line = next(ln for ln in md.splitlines() if ln.startswith("| W0.17_gwl0.8/W0.13_gwl0.8 | max_settlement |"))
    assert ("| yes |" in line) == (drift > 0)
