"""Figures, claims and report on synthetic artefacts (fabricate.py): every output exists,
14 claims with explicit verdicts, missing inputs reported as not measurable."""
from __future__ import annotations

import csv

import pytest

import fabricate
from leakdem import cli as leakdem_cli
from leakdem.cli import report as cli_report
from leakdem.report.claims import COLUMNS, VERDICTS, evaluate
from leakdem.report.figures import FIGURES
from leakdem.report.study import Study


@pytest.fixture(scope="module")
def study_files(tmp_path_factory):
    return fabricate.make_study(tmp_path_factory.mktemp("study"))


def _case_args(files, replicates=False):
    out = []
    cases = files["replicates"] if replicates else {k: [v] for k, v in files["cases"].items()}
    for name, paths in cases.items():
        for p in paths:
            out += ["--case", f"{name}={p}"]
    return out


def test_series_grouping_follows_table3(study_files):
    s = Study({k: [v] for k, v in study_files["cases"].items()}, study_files["bed"], study_files["shear"])
    assert len(s.runs) == 5
    assert s.baseline().names == ["2", "6"]
    assert [round(r.W, 2) for r in s.w_series()] == [0.13, 0.15, 0.17]
    assert [r.names[0] for r in s.gwl_series()] == ["4", "5", "2"]


IDS = ["C1", "C2", "C3", "C4", "C5", "C5z"] + [f"C{i}" for i in range(6, 15)] + ["H"]


def test_claims_cli_writes_every_line_with_its_kind(study_files, tmp_path):
    csv_path, md, loc = tmp_path / "claims.csv", tmp_path / "claims.md", tmp_path / "peak_location.md"
    rc = leakdem_cli.main(["-q", "claims", "--bed", str(study_files["bed"]), "--shear", str(study_files["shear"]),
                          "--calibration", str(study_files["calibration"]), *_case_args(study_files, True),
                          "--csv", str(csv_path), "--md", str(md), "--peak-location", str(loc)])
    assert rc == 0
    rows = list(csv.DictReader(open(csv_path)))
    # Fourteen claims and the horizon's anchor at each horizon: the calibrated one first,
    # then the paper's steps.
    assert [r["id"] for r in rows] == IDS * 2
    assert [r["horizon"] for r in rows] == ["calibrated"] * len(IDS) + ["paper_steps"] * len(IDS)
    assert tuple(rows[0]) == COLUMNS
    kinds = {r["id"]: r["kind"] for r in rows}
    assert kinds["C1"] == kinds["H"] == "anchor" and kinds["C3"] == "sanity"
    assert {i for i, k in kinds.items() if k == "prediction"} == set(IDS) - {"C1", "C3", "H"}
    for r in rows:
        assert r["verdict"] in VERDICTS and r["criterion"] and r["ours"]
        assert r["verdict_0.75x"] and r["verdict_1.25x"] and r["verdict_old_bands"] in VERDICTS
    # The synthetic study is shaped after the paper: its headline numbers come back, and
    # its calibrated horizon is where its baseline's peak has fallen 13.2 % (0.7 of the run).
    assert float(rows[0]["t_s"]) == pytest.approx(0.7 * 1.5, rel=0.08)
    assert float(rows[len(IDS)]["t_s"]) == pytest.approx(1.5)
    by = {r["id"]: r for r in rows[:len(IDS)]}
    assert "+32.0 %" in by["C7"]["ours"] and by["C7"]["verdict"] == "reproduced"
    assert "CI [+31" in by["C7"]["uncertainty"] and "discretisation unmeasured" in by["C7"]["uncertainty"]
    assert by["C7"]["n"] == "5 pairs" and by["C7"]["pair_correlation"].startswith("r = ")
    assert "+54.2 %" in by["C11"]["ours"] and "+16.8 %" in by["C11"]["ours"]
    assert by["C1"]["verdict"] == "reproduced"
    # At 1.25x the horizon the synthetic contact losses have run on past the paper's: fragile.
    assert by["C13"]["fragile"] == "fragile" and by["C7"]["fragile"] == "no"
    text = md.read_text()
    assert "| C14 |" in text and "At the calibrated horizon" in text and "At the paper-steps horizon" in text
    assert "longest portion of the evolution" in text      # the paper's sentence beside the criterion
    assert "not the paper's" in text                      # a 1.6 m box: its verdicts mean nothing
    assert "**13 of 13 predictions reproduced, 0 not reproduced, 0 not measurable**" in text
    assert "Anchors (stated, not counted): C1 reproduced, H" in text
    assert text.index("## Summary") < text.index("## Horizons")   # the result first
    assert "calibrated on the recorded domain peak" in text
    assert "Where the peak vertical stress lies" in loc.read_text()


def test_claims_take_the_ladders_discretisation_errors(study_files, tmp_path):
    disc = tmp_path / "discretisation.csv"
    disc.write_text("quantity,rel_error,source\nmax_settlement,0.05,ladder test\npeak_szz,0.02,ladder test\n")
    csv_path = tmp_path / "claims.csv"
    args = ["-q", "claims", "--bed", str(study_files["bed"]), "--shear", str(study_files["shear"]),
            *_case_args(study_files, True), "--csv", str(csv_path)]
    assert leakdem_cli.main(args + ["--discretisation", str(disc)]) == 0
    by = {r["id"]: r for r in list(csv.DictReader(open(csv_path)))[:len(IDS)]}
    # The settlement's own error is not a change's: C7 stays without one ...
    assert "discretisation unmeasured" in by["C7"]["uncertainty"]
    assert "discretisation 2.0 %" in by["C12"]["uncertainty"]
    # ... until the ladder has measured the change itself: 5 % of 1.32 in quadrature.
    disc.write_text("quantity,rel_error,source\nchange:max_settlement,0.05,ladder pairs\n")
    assert leakdem_cli.main(args + ["--discretisation", str(disc)]) == 0
    by = {r["id"]: r for r in list(csv.DictReader(open(csv_path)))[:len(IDS)]}
    assert "discretisation 6.6 % in quadrature" in by["C7"]["uncertainty"], by["C7"]["uncertainty"]
    disc.write_text("quantity,rel_error,source\nsettlement,0.05,typo\n")
    assert leakdem_cli.main(args + ["--discretisation", str(disc)]) == 2


def test_missing_inputs_are_not_measurable(study_files):
    # Only two cases, no water series, no shear: C1 and the GWL claims cannot be measured.
    cases = {"1": [study_files["cases"]["1"]], "2": [study_files["cases"]["2"]]}
    claims = {c.id: c for c in evaluate(Study(cases, study_files["bed"], None))}
    assert len(claims) == len(IDS)  # keyed by id: the last horizon's
    for cid in ("C1", "C10", "C11", "C12", "C13"):
        assert claims[cid].verdict == "not measurable", cid
        assert claims[cid].ours.startswith("not measurable: ")
    # One packing per case: no paired spread, so C7 is not measurable.
    assert claims["C7"].verdict == "not measurable" and "a spread needs 2 paired packings" in claims["C7"].ours


def test_figures_cli_writes_every_png(study_files, tmp_path):
    out = tmp_path / "figures"
    rc = leakdem_cli.main(["-q", "figures", "--bed", str(study_files["bed"]), "--shear", str(study_files["shear"]),
                          *_case_args(study_files), "--out-dir", str(out)])
    assert rc == 0
    for name in FIGURES:
        p = out / f"{name}.png"
        assert p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    import json
    status = json.loads((out / "status.json").read_text())
    # Every input is there, so no figure may be a placeholder (Figure 5 included: the
    # fabricated shear artefact is the real writer's layout), except the variation figures
    # V1-V4: Table 3's cases are crown cases on a uniform bed, which they say.
    assert {k: v for k, v in status.items() if v and not k.startswith("figV")} == {}
    assert all(status[k] for k in status if k.startswith("figV"))
    assert set(status) == set(FIGURES)
    # --strict turns a placeholder into a failure: a missing shear artefact makes one.
    rc = leakdem_cli.main(["-q", "figures", "--bed", str(study_files["bed"]), *_case_args(study_files),
                          "--out-dir", str(tmp_path / "strict"), "--only", "fig05_shear", "--strict"])
    assert rc == 1


def test_figures_without_water_are_placeholders_not_failures(study_files, tmp_path):
    out = tmp_path / "dry"
    cases = ["--case", f"4={study_files['cases']['4']}"]
    rc = leakdem_cli.main(["-q", "figures", "--bed", str(study_files["bed"]), *cases, "--out-dir", str(out)])
    assert rc == 0
    import json
    status = json.loads((out / "status.json").read_text())
    assert "no case with water" in status["fig06_flow_field"]
    assert status["fig12_peak_displacement_by_W"]
    assert all((out / f"{n}.png").exists() for n in FIGURES)


def test_report_has_claims_cases_figures_and_provenance(study_files, tmp_path):
    figs, csv_path, bench = tmp_path / "figures", tmp_path / "claims.csv", tmp_path / "benchmarks"
    args = ["--bed", str(study_files["bed"]), "--shear", str(study_files["shear"]),
            "--calibration", str(study_files["calibration"]), *_case_args(study_files)]
    assert leakdem_cli.main(["-q", "claims", *args, "--csv", str(csv_path)]) == 0
    assert leakdem_cli.main(["-q", "figures", *args, "--out-dir", str(figs), "--only", "fig04_model"]) == 0
    (bench / "cases").mkdir(parents=True)
    (bench / "cases" / "W0.15_gwl4_r0.tsv").write_text("s\th:m:s\tmax_rss\n42.0\t0:00:42\t512\n")
    out = tmp_path / "report.md"
    assert leakdem_cli.main(["-q", "report", *args, "--claims", str(csv_path), "--figures-dir", str(figs),
                            "--benchmarks", str(bench), "--out", str(out)]) == 0
    text = out.read_text()
    for part in ("## Claims", "## Calibration (paper Sec. 2.3)", "| 2 | 0.243 | 0.3 | 2 | 30.20 |",
                 "## Cases (paper Table 3)", "## Figures", "## Provenance", "| C13 |",
                 "figures/fig04_model.png", "cases/W0.15_gwl4_r0 | 42.0", "W0.15_gwl4_r0.h5` (shared with case 6)"):
        assert part in text, part


@pytest.mark.parametrize("cmd,unit", [("figures", "stresses kPa"), ("claims", "Angles in deg"),
                                      ("report", "wall times in s")])
def test_subcommand_help_gives_units(cmd, unit, capsys):
    with pytest.raises(SystemExit) as exc:
        leakdem_cli.main([cmd, "--help"])
    assert exc.value.code == 0
    assert unit in " ".join(capsys.readouterr().out.split())


def test_add_report_parsers_registers_on_any_parser():
    import argparse
    ap = argparse.ArgumentParser(prog="leakdem")
    cli_report.add_report_parsers(ap.add_subparsers(dest="command"))
    args = ap.parse_args(["claims", "--csv", "x.csv", "--case", "2=a.h5"])
    assert args.func is cli_report.cmd_claims and args.case == ["2=a.h5"]


def _c1(study_files, tmp_path, **calibration):
    from leakdem.report.claims import c1
    cal = fabricate.make_calibration(tmp_path / "cal.h5", **calibration) if calibration else None
    return c1(Study({}, None, study_files["shear"], calibration=cal))


def test_c1_reports_the_calibrated_angle_its_micro_parameters_and_table2s_own(study_files, tmp_path):
    ours, ok = _c1(study_files, tmp_path, trials=((0.3, 0.3, 2.0, 35.46), (0.2433, 0.3, 2.0, 30.9)))
    assert ok
    assert "calibrated phi = 30.90 deg" in ours and "mu = 0.2433" in ours and "mu_r = 0.3" in ours
    phi_t2 = Study({}, None, study_files["shear"]).shear_summary()["friction_angle_deg"]
    assert f"Table 2's own angle {phi_t2:.2f} deg" in ours  # the fabricated shear.h5
    assert "|phi - 28.9| = 2.00 deg" in ours


@pytest.mark.parametrize("trials,why", [
    (((0.3, 0.3, 2.0, 35.46), (0.25, 0.3, 2.0, 32.0)), "outside the tolerance of 30.65"),
    (((0.3, 0.3, 2.0, 35.46), (0.15, 0.3, 2.0, 29.6)), "outside the tolerance of 30.65, though near the lab"),
])
def test_c1_fails_a_calibration_off_the_papers_angle(study_files, tmp_path, trials, why):
    ours, ok = _c1(study_files, tmp_path, trials=trials, converged=False)
    assert not ok, why
    assert "NOT converged" in ours


def test_c1_fails_within_tolerance_but_outside_the_papers_lab_acceptance(study_files, tmp_path):
    # A loose tolerance lets 31.5 deg through the first test; the paper's +-2 of 28.9 does not.
    ours, ok = _c1(study_files, tmp_path, trials=((0.3, 0.3, 2.0, 31.5),), tol_deg=1.5)
    assert not ok and "|phi - 28.9| = 2.60 deg" in ours


def test_c1_with_table2_measures_table2s_own_angle(tmp_path):
    shear = fabricate.make_shear(tmp_path / "shear.h5", phi_deg=35.5)
    from leakdem.report.claims import c1
    ours, ok = c1(Study({}, None, shear))
    phi = Study({}, None, shear).shear_summary()["friction_angle_deg"]
    assert phi > 33 and not ok and "contact.source: table2" in ours and f"phi = {phi:.2f}" in ours


def test_c1_of_a_calibrated_profile_without_its_calibration_is_not_measurable(study_files):
    from leakdem.report.claims import evaluate
    claims = {c.id: c for c in evaluate(Study({}, None, study_files["shear"],
                                              config={"contact": {"source": "calibrated"}}))}
    assert claims["C1"].verdict == "not measurable" and "calibration" in claims["C1"].ours


def test_calibration_summary(study_files):
    s = Study({}, None, None, calibration=study_files["calibration"]).calibration_summary()
    assert s["target_deg"] == 30.65 and s["tol_deg"] == 1.0 and s["converged"] and s["n_trials"] == 2
    assert s["chosen"] == {"friction": 0.243, "rolling_friction": 0.3, "stiffness_ratio": 2.0}
    assert s["phi_deg"] == pytest.approx(30.2)
    assert [t["phi_deg"] for t in s["trials"]] == [35.5, 30.2]
    from leakdem.report.study import Missing
    with pytest.raises(Missing):
        Study({}, None, None).calibration_summary()
