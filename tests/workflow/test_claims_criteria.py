"""Every claim's criterion can fail: one edit of the synthetic study (fabricate.py) per
claim that must turn its verdict at the calibrated horizon from "reproduced" to "not
reproduced" (or, for a trend within the replicates' spread, "not measurable")."""
from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

import fabricate
from leakdem.report.claims import evaluate, jam_table
from leakdem.report.horizon import calibrated_time, horizons, smooth
from leakdem.report.study import Run, Study


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return fabricate.make_study(tmp_path_factory.mktemp("base"))


@pytest.fixture
def files(base, tmp_path):
    """A private copy of the synthetic study, to be edited."""
    out = {"bed": tmp_path / "bed.h5", "shear": tmp_path / "shear.h5", "cases": {}}
    shutil.copy(base["bed"], out["bed"])
    shutil.copy(base["shear"], out["shear"])
    (tmp_path / "cases").mkdir()
    for name, p in base["cases"].items():
        q = tmp_path / "cases" / p.name
        if not q.exists():
            shutil.copy(p, q)
        out["cases"][name] = q
    return out


def _verdicts(files, extra=None):
    cases = {k: [v] for k, v in files["cases"].items()}
    for k, v in (extra or {}).items():
        cases[k] = v
    claims = evaluate(Study(cases, files["bed"], files["shear"]))
    return {c.id: c for c in claims if c.horizon == "calibrated"}


def _edit(path, fn):
    with h5py.File(path, "r+") as f:
        fn(f)


def _set(f, name, value):
    f[name][...] = value


def test_every_claim_passes_on_the_unedited_study(files):
    v = _verdicts(files)
    # C10 and C13 are shaped off the paper's numbers in the synthetic study; C1's counterexamples
    # are in test_report.py (the calibration).
    assert {k for k, c in v.items() if c.verdict == "reproduced"} >= {
        "C2", "C3", "C4", "C6", "C7", "C8", "C9", "C11", "C12", "C14"}, {k: c.ours for k, c in v.items()}


BASE = "2"   # W 15 cm, GWL 4 m


def _case(files, name):
    return files["cases"][name]


EDITS = {
    # Settlement already at the threshold when the first grain goes: no quiet initial stage.
    "C2": lambda fl: _edit(_case(fl, BASE), lambda f: _set(f, "series/max_settlement",
                                                             f["series/max_settlement"][()] + 0.05)),
    # The bed's stress no longer grows with depth.
    "C3": lambda fl: _edit(fl["bed"], lambda f: _set(f, "stress_field/szz", f["stress_field/szz"][()][::-1])),
    # The stress above the opening as high as at the shoulders.
    "C4": lambda fl: _edit(_case(fl, BASE), lambda f: _set(f, "stress/szz", np.broadcast_to(
        f["series/shoulder_left_szz"][()][:, None, None], f["stress/szz"].shape))),
    # Shoulders that keep their stress: no fall, no descent.
    "C5": lambda fl: _edit(_case(fl, BASE), lambda f: _set(f, "stress/szz", np.broadcast_to(
        f["stress/szz"][()][len(f["stress/szz"]) // 3], f["stress/szz"].shape))),
    # A bin that gains contacts.
    "C6": lambda fl: _edit(_case(fl, BASE), lambda f: _set(f, "fabric/counts_domain", np.where(
        np.arange(f["fabric/counts_domain"].shape[1])[None, :] == 3, 2 * f["fabric/counts0_domain"][3],
        f["fabric/counts_domain"][()]))),
    # The largest opening settles like the smallest.
    "C7": lambda fl: _copy_series(fl, "1", "3", "max_settlement"),
    # The largest opening moves like the smallest.
    "C8": lambda fl: _copy_series(fl, "1", "3", "peak_disp"),
    # A surge 30 % higher for the largest opening.
    "C9": lambda fl: _edit(_case(fl, "3"), lambda f: _set(f, "series/peak_szz", 1.3 * f["series/peak_szz"][()])),
    # The highest water level settles like the driest.
    "C11": lambda fl: _copy_series(fl, "4", BASE, "max_settlement"),
    # The dry case surges highest.
    "C12": lambda fl: _edit(_case(fl, "4"), lambda f: _set(f, "series/peak_szz", 1.4 * f["series/peak_szz"][()])),
    # The pit's flanks at 45 degrees, far from the material's 29.
    "C14": lambda fl: _edit(_case(fl, BASE), _steep_flanks),
}


def _copy_series(fl, src, dst, name):
    with h5py.File(_case(fl, src), "r") as f:
        y = f[f"series/{name}"][()]
    _edit(_case(fl, dst), lambda f: _set(f, f"series/{name}", y))


def _steep_flanks(f):
    x = f["surface/x"][()]
    s = f["surface/s"][()]
    xp = 0.8
    depth = s.max(axis=1, keepdims=True)
    prof = np.clip(depth - np.abs(x - xp)[None, :] * np.tan(np.radians(45.0)), 0, None)
    _set(f, "surface/s", prof)


@pytest.mark.parametrize("cid", sorted(EDITS, key=lambda c: int(c[1:])))
def test_criterion_fails_on_its_counterexample(files, cid):
    assert _verdicts(files)[cid].verdict == "reproduced"
    EDITS[cid](files)
    got = _verdicts(files)[cid]
    assert got.verdict == "not reproduced", got.ours


def test_c10_fails_when_delta_hv_peaks_at_the_largest_opening(files):
    # The synthetic study already has Delta_HV largest at 17 cm: C10 must not pass it.
    got = _verdicts(files)["C10"]
    assert got.verdict == "not reproduced" and "peaks at 17 cm" in got.ours


def test_c13_fails_off_the_paper_percentages(files):
    # The synthetic study's Delta_HV change (+157 %) is far outside +19..+57 %.
    got = _verdicts(files)["C13"]
    assert got.verdict == "not reproduced", got.ours


def test_trend_within_replicate_spread_is_not_measurable(files, tmp_path):
    # Three baseline replicates whose settlement differs by +-40 %: a +32 % effect is noise.
    reps = [files["cases"][BASE]]
    for k, f_ in enumerate((0.6, 1.4)):
        q = tmp_path / f"rep{k + 1}.h5"
        shutil.copy(files["cases"][BASE], q)
        _edit(q, lambda f: _set(f, "series/max_settlement", f_ * f["series/max_settlement"][()]))
        reps.append(q)
    v = _verdicts(files, {BASE: reps, "6": reps})
    assert v["C7"].verdict == "not measurable" and "within the baseline replicates' spread" in v["C7"].ours
    assert v["C11"].verdict == "not measurable"
    # Replicates that agree leave the verdict to the criterion.
    same = [files["cases"][BASE]] * 1 + [tmp_path / "same1.h5", tmp_path / "same2.h5"]
    for q in same[1:]:
        shutil.copy(files["cases"][BASE], q)
    v = _verdicts(files, {BASE: same, "6": same})
    assert v["C7"].verdict == "reproduced", v["C7"].ours


def _jam(f):
    # The opening arches at once: nothing leaves, the surface never moves.
    for k in ("id", "t", "mass", "x", "z", "kind"):
        data = f[f"removed/{k}"][()]
        del f[f"removed/{k}"]
        f["removed"].create_dataset(k, data=data[:0])
    for name in ("max_settlement", "removed_mass", "pit_width"):
        _set(f, f"series/{name}", 0.0 * f[f"series/{name}"][()])


def test_jammed_replicate_is_counted_and_kept_out_of_the_spread(files, tmp_path):
    # A jammed realisation is the other outcome, not noise: with it in the spread a +32 %
    # effect would drown in a 100 % "spread". Left out and named, the flowing ones decide.
    reps = [files["cases"][BASE]]
    for k in range(1, 4):
        q = tmp_path / f"rep{k}.h5"
        shutil.copy(files["cases"][BASE], q)
        _edit(q, lambda f, k=k: f.attrs.__setitem__("seed", k + 1))
        reps.append(q)
    _edit(reps[2], _jam)
    assert Run(reps[2]).opening_jammed() and not Run(reps[1]).opening_jammed()
    v = _verdicts(files, {BASE: reps, "6": reps})
    assert v["C7"].verdict == "reproduced", v["C7"].ours
    assert "n = 3 flowing; 1 of 4 replicates jammed at once (seed 3)" in v["C7"].ours
    # Two flowing of three: the spread is not measured, and the note says why.
    v = _verdicts(files, {BASE: reps[:3], "6": reps[:3]})
    assert "2 flowing of 3 baseline replicates needed" in v["C7"].ours
    rows = {r["case"]: r for r in jam_table(Study({BASE: reps, "6": reps, **{k: [p] for k, p in files["cases"].items()
                                                                            if k not in (BASE, "6")}},
                                                  files["bed"], files["shear"]))}
    assert rows[f"{BASE} = 6"]["jammed"] == 1 and rows[f"{BASE} = 6"]["jammed_seeds"] == [3]


def test_calibrated_horizon_is_the_papers_fall_on_the_smoothed_series():
    t = np.linspace(0.0, 10.0, 101)
    y = np.where(t < 2.0, 60e3 + 8e3 * t, 76e3 - 2e3 * (t - 2.0))
    th = calibrated_time(t, y, window_s=0.0)
    assert th == pytest.approx(2.0 + 10e3 / 2e3, abs=0.05)         # 76 -> 66 kPa after 5 s
    assert np.isnan(calibrated_time(t, np.full_like(t, 5e4)))       # never falls: no horizon
    noisy = y + 3e3 * np.where(np.arange(t.size) % 2, 1.0, -1.0)    # flicker of +-3 kPa
    # Smoothed, the flicker no longer decides; the rounded surge moves the horizon a little.
    assert calibrated_time(t, noisy, window_s=1.0) == pytest.approx(th, abs=0.5)
    assert calibrated_time(t, noisy, window_s=0.0) < th - 1.0       # unsmoothed, it would
    assert smooth(t, noisy, 1.0)[50] == pytest.approx(y[50], rel=0.02)


def test_no_horizon_makes_time_dependent_claims_not_measurable(files):
    for name in ("2",):
        _edit(_case(files, name), lambda f: _set(f, "series/peak_szz", np.full(f["series/peak_szz"].shape, 5e4)))
    s = Study({k: [v] for k, v in files["cases"].items()}, files["bed"], files["shear"])
    assert [h.name for h in horizons(s)] == ["paper_steps"]


def test_claims_at_an_early_horizon_shorter_than_the_smoothing_window(files):
    # A horizon a few samples in: every claim still answers (a verdict or "not measurable").
    from leakdem.report.claims import evaluate_at
    from leakdem.report.horizon import Horizon
    s = Study({k: [v] for k, v in files["cases"].items()}, files["bed"], files["shear"])
    for c in evaluate_at(s, Horizon("probe", 0.06, "")):
        assert c.verdict in ("reproduced", "not reproduced", "not measurable"), c.id


def test_claim_c1_lists_each_layer_calibrated_on_its_own():
    import json
    from types import SimpleNamespace
    from leakdem.report.claims import _layer_calibrations
    record = {"layers": [
        {"name": "sand", "friction": 0.21, "rolling_friction": 0.3},
        {"name": "fill", "friction": 0.41, "rolling_friction": 0.3,
         "calibration": {"phi_deg": 35.8, "n_trials": 3, "converged": True, "target_deg": 36.0, "tol_deg": 2.0}}]}
    run = SimpleNamespace(attrs={"contact_json": json.dumps(record)})
    text = _layer_calibrations(SimpleNamespace(baseline=lambda: run))
    assert "layer fill calibrated on its own grains: phi = 35.80 deg with mu = 0.41" in text
    assert "converged on 36 +- 2 deg" in text and "sand" not in text
    uniform = SimpleNamespace(attrs={"contact_json": json.dumps({"source": "calibrated"})})
    assert _layer_calibrations(SimpleNamespace(baseline=lambda: uniform)) == ""
