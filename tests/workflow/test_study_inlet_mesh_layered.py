"""The inlet, mesh-convergence and layered studies (leakdem.studies.inlet,
.mesh_convergence, .layered) on synthetic inputs: what they plan, the numbers their tables
report and the provenance their run outputs carry; no simulation."""
import copy
import csv
import json
import math
import subprocess
import sys

import h5py
import numpy as np
import pytest
import yaml
from snakemake.utils import validate

import fabricate
from conftest import REPO
from leakdem.config import RunConfig
from leakdem.studies import inlet, layered, mesh_convergence as mc

SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"


def _profile(name="config/config.yaml"):
    cfg = yaml.safe_load((REPO / name).read_text())
    cfg["cases"] = {str(k): v for k, v in cfg["cases"].items()}
    return cfg


def _effective(name="config/config.yaml", **seepage):
    """A profile as the workflow records it (results/<profile>/config.yaml): validated,
    every default filled in."""
    cfg = _profile(name)
    cfg["seepage"] = dict(cfg.get("seepage") or {}, **seepage)
    validate(cfg, str(SCHEMA))
    return cfg


@pytest.mark.parametrize("module, option", [("inlet", "--factors"), ("mesh_convergence", "--kernels"),
                                            ("layered", "--at")])
def test_each_study_runs_as_a_module_and_shows_its_options(module, option):
    proc = subprocess.run([sys.executable, "-m", f"leakdem.studies.{module}", "--help"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage:") and option in proc.stdout


# ------------------------------------------------------------------ mesh convergence

@pytest.mark.parametrize("name", ["config/config.yaml", "config/smoke.yaml", "config/examples/two_layer.yaml"])
def test_the_profile_is_filled_in_as_the_workflow_fills_it(name):
    ours, theirs = _profile(name), _profile(name)
    validate(theirs, str(SCHEMA))
    assert mc.validated(ours, SCHEMA) == theirs
    assert ours["seepage"]["cell_far_diameters"] == 6.67  # a default the profiles leave out


def test_the_profile_is_refused_where_the_schema_refuses_it():
    cfg = _profile()
    cfg["seepage"]["porosity_method"] = "nearest"
    with pytest.raises(Exception, match="nearest"):
        mc.validated(cfg, SCHEMA)


def test_a_variant_sets_the_method_the_kernel_and_both_cell_sizes(monkeypatch):
    monkeypatch.chdir(REPO)  # the profile and the schema are read from the repository's root
    base, case = mc.base_config(REPO / "config" / "config.yaml", 5.0)
    assert case == "2" and base["particles"]["particle_scale"] == 5.0 and list(base["cases"]) == ["2"]
    keep = copy.deepcopy(base)
    far, defect = base["seepage"]["cell_far_diameters"], base["seepage"]["cell_defect_diameters"]
    v = mc.variant(base, "kernel", 4, 0.5)
    assert v["seepage"]["porosity_method"] == "kernel" and v["seepage"]["kernel_diameters"] == 4.0
    assert v["seepage"]["cell_far_diameters"] == pytest.approx(0.5 * far)
    assert v["seepage"]["cell_defect_diameters"] == pytest.approx(0.5 * defect)
    c = mc.variant(base, "centre", None, 0.25)
    assert c["seepage"]["porosity_method"] == "centre"
    assert c["seepage"]["kernel_diameters"] == base["seepage"]["kernel_diameters"]  # no kernel: left as it was
    assert c["seepage"]["cell_far_diameters"] == pytest.approx(0.25 * far)
    # nothing else changes, and the base is not touched
    assert base == keep
    changed = {k for k in v["seepage"] if v["seepage"][k] != base["seepage"][k]}
    assert changed <= {"porosity_method", "kernel_diameters", "cell_far_diameters", "cell_defect_diameters"}
    assert {k: x for k, x in v.items() if k != "seepage"} == {k: x for k, x in base.items() if k != "seepage"}


def test_the_plan_names_each_method_kernel_mesh_and_replicate():
    plan = mc.plan_runs([1.0, 0.5], [2.0, 4.0], centre=True, replicates=[1, 2])
    assert [p[0] for p in plan] == ["centre-m1", "centre-m0.5", "kernel2-m1", "kernel2-m0.5", "kernel4-m1",
                                    "kernel4-m0.5", "kernel2-m1-rep1", "kernel2-m1-rep2"]
    assert plan[-1] == ("kernel2-m1-rep2", "kernel", 2.0, 1.0, 2)
    assert mc.plan_runs([1.0], [], replicates=[1]) == [("centre-m1-rep1", "centre", None, 1.0, 1)]


def _row(name, factor, rep, mass, settle, width, q0, q1):
    return {"name": name, "method": "kernel", "kernel": 4.0, "factor": factor, "replicate": rep,
            "removed_mass": mass, "max_settlement": settle, "pit_width": width, "inflow0": q0, "inflow": q1,
            "wall_seconds": 60.0}


def test_the_tables_give_each_mesh_against_the_finest_and_the_noise_floor():
    rows = [_row("kernel4-m1", 1.0, 0, 110.0, 0.30, 1.0, 2.0, 3.0),
            _row("kernel4-m0.25", 0.25, 0, 100.0, 0.25, 1.0, 2.0, 4.0),
            _row("kernel4-m1-rep1", 1.0, 1, 90.0, 0.20, 1.0, 2.0, 3.0)]
    L = mc.table_lines(rows, "2", 5.0, header=["- date: x", ""])
    assert L[:3] == ["", "# case 2, particle_scale 5; end of run", "- date: x"]
    # deviations of the factor-1 run from the finest mesh: (110 - 100) / 100, (0.30 - 0.25) / 0.25, 0, 0, -25 %
    assert "| kernel4-m1 (ref kernel4-m0.25) | +10.0 % | +20.0 % | +0.0 % | +0.0 % | -25.0 % |" in L
    assert "| kernel4-m0.25 (ref kernel4-m0.25) | +0.0 % | +0.0 % | +0.0 % | +0.0 % | +0.0 % |" in L
    assert not any(line.startswith("| kernel4-m1-rep1 (ref") for line in L)  # replicates: no deviation row
    # noise floor over the two realisations at factor 1: range over mean, (110 - 90) / 100, (0.3 - 0.2) / 0.25
    noise = next(line for line in L if line.startswith("noise floor"))
    assert noise.startswith("noise floor (2 realisations of kernel4-m1): eroded mass 20.0 %, settlement 40.0 %")


# ---------------------------------------------------------------------------- inlet

class _Series:
    def __init__(self, **series):
        self._s = {k: np.asarray(v, float) for k, v in series.items()}

    def series(self, name):
        return self._s[name]


def test_the_mean_inflow_is_over_the_horizon_and_skips_empty_samples():
    r = _Series(t=[0.0, 1.0, 2.0, 3.0, 4.0], inflow=[0.0, 2.0, 4.0, np.nan, 8.0])
    assert inlet.mean_inflow(r, 2.0) == pytest.approx(3.0)       # (2 + 4) / 2: the empty start left out
    assert inlet.mean_inflow(r, 4.0) == pytest.approx(14.0 / 3)  # NaN left out
    assert math.isnan(inlet.mean_inflow(r, 0.5))
    assert inlet.reference_flux(3.0, 8.0) == pytest.approx(0.375)


def test_the_peak_shares_count_the_samples_in_each_zone():
    g = {"pipe_z": 1.0, "pipe_diameter": 0.4}  # crown at 1.2 m, springline at 1.0 m
    r = _Series(peak_szz_x=np.zeros(4), peak_szz_z=[1.5, 1.2, 1.1, 0.5])
    assert inlet.zone_shares(r, g) == {"above the crown": 0.25, "beside the pipe, upper half": 0.5,
                                       "beside the pipe, lower half or below": 0.25}


def _duration(cfg, fraction):
    run = RunConfig.from_dict({k: v for k, v in cfg.items() if k in RunConfig.SECTIONS})
    return fraction * run.duration() * run.time_factor()


def test_under_the_default_onset_inlet_the_head_and_flux_multiples_are_run_but_not_its_own_flux():
    cfg = _effective()
    assert inlet.profile_inlet(cfg) == "onset_flux"  # the default profile's inlet
    runs = inlet.plan_runs(cfg, 0.25, [1.0, 2.0, 5.0], 0.5)
    assert list(runs) == ["head", "flux-x2", "flux-x5"]
    head, flux2, flux5 = (runs[n][0]["seepage"] for n in runs)
    assert (head["top_boundary"], head["top_flux"]) == ("head", 0.0) and math.isnan(runs["head"][1])
    assert (flux2["top_boundary"], flux2["top_flux"]) == ("flux", pytest.approx(0.5))
    assert flux5["top_flux"] == pytest.approx(1.25) and runs["flux-x5"][1] == pytest.approx(1.25)
    for c, _ in runs.values():
        assert list(c["cases"]) == ["2"] and "replicates" not in c["cases"]["2"]
        assert c["leakage"]["replicates"] == 1 and c["sweep"] == {} and c["profile"] == "inlet"
        assert c["leakage"]["duration"] == pytest.approx(_duration(cfg, 0.5))
        RunConfig.from_dict({k: v for k, v in c.items() if k in RunConfig.SECTIONS})  # a valid run
    assert inlet.own_top_flux(cfg, 0.25) == 0.25
    assert cfg["seepage"]["top_boundary"] == "onset_flux"  # the profile is not changed


def test_under_a_head_default_the_onset_inlet_and_every_flux_multiple_are_run():
    cfg = _effective(top_boundary="head")
    runs = inlet.plan_runs(cfg, 0.25, [1.0, 2.0], 0.4)
    assert list(runs) == ["onset_flux", "flux-x1", "flux-x2"]
    assert runs["onset_flux"][0]["seepage"]["top_boundary"] == "onset_flux"
    assert runs["flux-x1"][0]["seepage"]["top_flux"] == pytest.approx(0.25)
    assert math.isnan(inlet.own_top_flux(cfg, 0.25))


def test_under_a_flux_default_its_own_flux_is_not_rerun_and_recharge_is_refused():
    cfg = _effective(top_boundary="flux", top_flux=0.3)
    assert list(inlet.plan_runs(cfg, 0.3, [1.0, 3.0], 0.5)) == ["head", "onset_flux", "flux-x3"]
    assert inlet.own_top_flux(cfg, 0.29) == 0.3
    with pytest.raises(ValueError, match="recharge"):
        inlet.plan_runs(_effective(top_boundary="recharge", top_flux=0.3), 0.3, [1.0], 0.5)


def test_the_inlet_table_reads_finished_runs_and_carries_its_provenance(tmp_path, capsys):
    """A profile folder whose reruns are already there: nothing is run, the table is written."""
    cfg = _effective("config/smoke.yaml", top_boundary="onset_flux")
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    g = dict(cfg["geometry"])
    (tmp_path / "cases").mkdir()
    (tmp_path / "inlet" / "cases").mkdir(parents=True)
    fabricate.make_case(tmp_path / "cases" / "W0.15_gwl4_r0.h5", "2", 0.15, 4.0, geom=g)
    fabricate.make_case(tmp_path / "inlet" / "cases" / "head.h5", "2", 0.15, 4.0, geom=g, jitter=0.1)
    fabricate.make_case(tmp_path / "inlet" / "cases" / "flux-x2.h5", "2", 0.15, 4.0, geom=g, jitter=0.2)
    assert inlet.main(["--results", str(tmp_path), "--factors", "1", "2", "--jobs", "1"]) == 0
    q0 = 1e-4 * 0.15 * 4.0            # the fabricated baseline's inflow (m^2/s)
    flux0 = q0 / g["width"]           # over the smoke box's top: 3.75e-5 m/s
    out = tmp_path / "inlet"
    assert sorted(p.name for p in (out / "configs").iterdir()) == ["flux-x2.yaml", "head.yaml"]
    assert yaml.safe_load((out / "configs" / "flux-x2.yaml").read_text())["seepage"]["top_flux"] == \
        pytest.approx(2 * flux0)
    rows = list(csv.DictReader((out / "inlet_study.csv").open()))
    assert [r["run"] for r in rows] == ["onset_flux (default)", "head", "flux-x2"]
    assert float(rows[0]["top_flux_ms"]) == pytest.approx(flux0) and rows[1]["top_flux_ms"] == ""
    assert float(rows[2]["top_flux_ms"]) == pytest.approx(2 * flux0)
    assert float(rows[0]["inflow_m2s"]) == pytest.approx(q0)
    assert list(rows[0])[-3:] == ["date", "revision", "machine"]
    for k in ("date", "revision", "machine"):
        assert len({r[k] for r in rows}) == 1 and rows[0][k]
    md = (out / "inlet_study.md").read_text().splitlines()
    assert md[0] == "# Seepage inlet study (baseline, case 2)" and md[2].startswith("- date: ")
    assert md[3].startswith(f"- revision: {rows[0]['revision']}") and md[3].endswith("artefacts computed at 0000000")
    assert md[4] == f"- machine: {rows[0]['machine']}"
    assert md[5] == (f"- command: `python -m leakdem.studies.inlet --results {tmp_path} --factors 1 2 --jobs 1 "
                     "--duration-fraction 0.5`")
    assert "x1 is the profile's own inlet at its own flux" in "\n".join(md)
    assert any(line.startswith("| flux-x2 | 7.5e-05 | 6e-05 |") for line in md)
    assert capsys.readouterr().out.splitlines()[0] == md[0]


# --------------------------------------------------------------------------- layered

def _case(path, ids, masses, kinds, revision="abcdef1" + "0" * 33):
    """A case artefact with what the layered comparison reads: a run 1.2 s long sampled
    every 0.4 s and the removed grains' log."""
    path.parent.mkdir(parents=True, exist_ok=True)
    t = np.array([0.0, 0.4, 0.8, 1.2])
    er = np.asarray(kinds) == 1
    with h5py.File(path, "w") as f:
        f.attrs.update({"kind": "leakdem-case", "case": "2", "gwl": 0.8, "duration": 1.2, "wall_seconds": 33.33,
                        "removed_mass": float(np.sum(np.asarray(masses)[er])), "removed_count": int(er.sum()),
                        "git_revision": revision})
        s = f.create_group("series")
        for name, v in {"t": t, "max_settlement": [0.0, 0.01, 0.05, 0.123456], "pit_width": [0.0, 0.2, 0.5, 0.6789],
                        "pit_depth": [0.0, 0.01, 0.05, 0.11111], "inflow": [1e-4, 2e-4, 3e-4, 4.5e-4],
                        "outflow": [1e-4, 2e-4, 3e-4, 4.4e-4], "removed_mass": [0.0, 1.234, 5.0, 8.25]}.items():
            s.create_dataset(name, data=np.asarray(v, float))
        r = f.create_group("removed")
        r.create_dataset("id", data=np.asarray(ids, np.int64))
        r.create_dataset("mass", data=np.asarray(masses, float))
        r.create_dataset("kind", data=np.asarray(kinds, np.int64))
    return path


def test_the_layered_comparison_reports_the_hand_computed_numbers(tmp_path, capsys):
    two, uni = tmp_path / "two_layer", tmp_path / "uniform"
    two.mkdir()
    uni.mkdir()
    fabricate.make_bed(two / "bed.h5", interfaces=[0.4])
    fabricate.make_bed(uni / "bed.h5")
    with h5py.File(two / "bed.h5") as f:
        ids, layer = f["particles/id"][()], f["particles/layer"][()]
    lo, hi = ids[layer == 0], ids[layer == 1]
    # eroded (kind 1): two lower grains 1.5 + 2.5 kg/m, two upper ones 4.0 + 0.25 kg/m; a
    # grain removed another way (kind 2) counts in neither
    _case(two / "cases" / "W0.15_gwl4_r0.h5", [lo[0], lo[5], hi[0], hi[3], hi[1]], [1.5, 2.5, 4.0, 0.25, 100.0],
          [1, 1, 1, 1, 2])
    _case(uni / "cases" / "W0.15_gwl4_r0.h5", [0, 1], [2.0, 3.0], [1, 1], revision="1234567" + "0" * 33)
    bed, layer_of = layered.bed_summary(two)
    assert bed["interfaces_config"] == [0.4] and bed["interfaces_measured"] == [0.404]
    assert bed["particles_per_layer"] == {"layer0": int(lo.size), "layer1": int(hi.size)}
    c = layered.case_summary(two / "cases" / "W0.15_gwl4_r0.h5", layer_of, at=0.5)
    assert c["eroded_mass_by_layer"] == {"layer0": 4.0, "layer1": 4.25}
    assert (c["eroded_mass"], c["eroded_count"]) == (8.25, 4)
    assert (c["max_settlement"], c["pit_width"], c["pit_depth"]) == (0.1235, 0.679, 0.1111)  # rounded
    assert c["at_0.40s"] == {"eroded_mass": 1.23, "max_settlement": 0.01, "pit_width": 0.2}  # nearest 0.5 s: 0.4 s

    md = tmp_path / "out" / "layered.md"
    assert layered.main([str(two), str(uni), "--at", "0.5", "--out", str(md)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith(f"{two} ") and json.loads(printed[0][len(str(two)) + 1:]) == bed
    assert json.loads(printed[1].split(" ", 4)[-1]) == c  # the JSON lines stay as they were
    L = md.read_text().splitlines()
    assert L[0] == "# Layered and uniform profiles, case by case" and L[2].startswith("- date: ")
    assert L[3].endswith("artefacts computed at 0000000, 1234567, abcdef1")  # the beds' and the cases' revisions
    assert L[5] == f"- command: `python -m leakdem.studies.layered {two} {uni} --at 0.5 --out {md}`"
    beds = [line for line in L if line.startswith(f"| {two} |") or line.startswith(f"| {uni} |")]
    assert beds[0] == f"| {two} | {lo.size + hi.size} | 0.1600 | 0.4 | 0.404 | layer0 {lo.size}, layer1 {hi.size} |"
    assert beds[1].endswith("| 0.1600 | - | - | - |")
    case_rows = [line.split(" | ") for line in beds[2:]]
    two_row, uni_row = case_rows
    assert two_row[1:8] == ["W0.15_gwl4_r0.h5", "2", "0.8", "1.2", "8.25", "4", "layer0 4, layer1 4.25"]
    assert two_row[8:11] == ["0.1235", "0.679", "0.1111"] and two_row[11] == "0.00045"
    assert two_row[-4:] == ["0.40", "1.23", "0.01", "0.2 |"]
    assert uni_row[5:8] == ["5", "2", "-"]  # a uniform bed: no layers
