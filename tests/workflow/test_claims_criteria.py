"""Every criterion both ways: each claim is reproduced on the unedited synthetic study
(fabricate.py, shaped after the paper), and one edit per claim turns it to "not
reproduced" at the same reading time. Also: the not-measurable paths (noise, jams, an
unfinished pit), the old bands beside the new, the fragility columns and the horizon."""
from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

import fabricate
from leakdem.report.claims import evaluate, evaluate_at, jam_table
from leakdem.report.horizon import Horizon, calibrated_time, horizons, smooth
from leakdem.report.study import Run, Study

BASE = "2"   # W 15 cm, GWL 4 m


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return fabricate.make_study(tmp_path_factory.mktemp("base"))


@pytest.fixture(scope="module")
def reading(base):
    """The calibrated horizon of the unedited study: every edit is read at the same time."""
    return horizons(_study(base))[0]


def _study(files, extra=None):
    cases = {k: list(v) for k, v in files["replicates"].items()}
    cases.update(extra or {})
    return Study(cases, files["bed"], files["shear"], calibration=files["calibration"])


@pytest.fixture
def files(base, tmp_path):
    """A private copy of the synthetic study, to be edited."""
    out = {k: tmp_path / base[k].name for k in ("bed", "shear", "calibration")}
    for k in out:
        shutil.copy(base[k], out[k])
    (tmp_path / "cases").mkdir()
    out["replicates"] = {}
    for name, paths in base["replicates"].items():
        out["replicates"][name] = []
        for p in paths:
            q = tmp_path / "cases" / p.name
            if not q.exists():
                shutil.copy(p, q)
            out["replicates"][name].append(q)
    return out


def _verdicts(files, horizon, extra=None):
    claims = evaluate_at(_study(files, extra), horizon, fragility=False)
    return {c.id: c for c in claims}


def _edit(files, case, fn, all_replicates=True):
    """Apply ``fn(h5file)`` to a case (every replicate of it: the noise stays the study's)."""
    paths = files["replicates"][case] if all_replicates else files["replicates"][case][:1]
    for p in paths:
        with h5py.File(p, "r+") as f:
            fn(f)


def _set(f, name, value):
    f[name][...] = value


def _read(files, case, name):
    with h5py.File(files["replicates"][case][0], "r") as f:
        return f[name][()]


def test_every_claim_is_reproduced_on_the_unedited_study(files, reading):
    v = _verdicts(files, reading)
    assert set(v) == {f"C{i}" for i in range(1, 15)} | {"C5z", "H"}
    assert {k: c.verdict for k, c in v.items() if c.verdict != "reproduced"} == {}, {k: c.ours for k, c in v.items()}


def _shift_later(files, src, dst, name, dt):
    t = _read(files, src, "series/t")
    y = _read(files, src, f"series/{name}")
    _edit(files, dst, lambda f: _set(f, f"series/{name}", np.interp(t - dt, t, y, left=0.0)))


def _scale(files, case, name, k):
    _edit(files, case, lambda f: _set(f, name, k * f[name][()]))


def _copy(files, src, dst, name):
    y = _read(files, src, name)
    _edit(files, dst, lambda f: _set(f, name, y))


def _steep_flanks(f):
    x = f["surface/x"][()]
    s = f["surface/s"][()]
    depth = s.max(axis=1, keepdims=True)
    _set(f, "surface/s", np.clip(depth - np.abs(x - fabricate.GEOM["pipe_x"])[None, :] * np.tan(np.radians(45.0)),
                                 0, None))


def _flip_bed(files):
    with h5py.File(files["bed"], "r+") as f:
        _set(f, "stress_field/szz", f["stress_field/szz"][()][::-1])


EDITS = {
    # Settlement already at the threshold when the first grain goes: no quiet initial stage.
    "C2": lambda fl: _edit(fl, BASE, lambda f: _set(f, "series/max_settlement", f["series/max_settlement"][()] + 0.05)),
    # The bed's stress no longer grows with depth.
    "C3": lambda fl: _flip_bed(fl),
    # The stress above the opening as high as at the shoulders: a flat map at the peak.
    "C4": lambda fl: _edit(fl, BASE, lambda f: _set(f, "stress_fine/szz", np.broadcast_to(
        np.nanmax(f["stress_fine/szz"][()], axis=(1, 2))[:, None, None], f["stress_fine/szz"].shape))),
    # Shoulders that keep their stress and height: the map of the surge at every sample.
    "C5": lambda fl: _edit(fl, BASE, lambda f: _set(f, "stress_fine/szz", np.broadcast_to(
        f["stress_fine/szz"][6], f["stress_fine/szz"].shape))),
    # A bin that gains contacts (beyond its replicates' range, which the edit keeps at 0).
    "C6": lambda fl: _edit(fl, BASE, lambda f: _set(f, "fabric/counts_domain", np.where(
        np.arange(f["fabric/counts_domain"].shape[1])[None, :] == 3, 2 * f["fabric/counts0_domain"][3],
        f["fabric/counts_domain"][()]))),
    # The largest opening settles 10 % less than the smallest: the wrong sign, beyond the noise.
    "C7": lambda fl: _copy(fl, "1", "3", "series/max_settlement") or _scale(fl, "3", "series/max_settlement", 0.9),
    # The largest opening moves like the smallest, 0.15 s later.
    "C8": lambda fl: _shift_later(fl, "1", "3", "peak_disp", 0.15),
    # A surge 30 % higher for the largest opening (the paper's peak, above the pipe).
    "C9": lambda fl: _scale(fl, "3", "stress_fine/szz", 1.3),
    # The largest opening keeps the smallest one's contacts: R_H and R_V no longer fall with W.
    "C10": lambda fl: _copy(fl, "1", "3", "fabric/counts_domain"),
    # The dry case settles 20 % more than the highest water level.
    "C11": lambda fl: _copy(fl, BASE, "4", "series/max_settlement") or _scale(fl, "4", "series/max_settlement", 1.2),
    # The dry case surges highest.
    "C12": lambda fl: _scale(fl, "4", "stress_fine/szz", 1.4),
    # The dry case loses the 13 cm opening's contacts: R_V -2.4 %, R_H -5.4 %, Delta_HV +23 %.
    "C13": lambda fl: _copy(fl, "1", "4", "fabric/counts_domain"),
    # The finished pit's flanks at 45 degrees, far from the material's 30.2.
    "C14": lambda fl: _edit(fl, BASE, _steep_flanks),
    # A baseline surge half as high again as the paper's 76 kPa (the anchor line, stated).
    "H": lambda fl: _scale(fl, BASE, "stress_fine/szz", 1.5),
}


@pytest.mark.parametrize("cid", sorted(EDITS, key=lambda c: int(c[1:]) if c[1:] else 99))
def test_criterion_fails_on_its_counterexample(files, reading, cid):
    assert _verdicts(files, reading)[cid].verdict == "reproduced"
    EDITS[cid](files)
    got = _verdicts(files, reading)[cid]
    assert got.verdict == "not reproduced", got.ours


def _per_packing(files, case, name, factors):
    """Scale ``name`` of each of ``case``'s packings by its own factor."""
    for p, k in zip(files["replicates"][case], factors):
        with h5py.File(p, "r+") as f:
            _set(f, name, k * f[name][()])


def test_c7_is_judged_on_the_paired_change_not_on_half_the_paper(files, reading):
    # +20 % on every packing: inside the previous +16..+48 % band, but the paper's +32 % is
    # outside our prediction interval of one paired change (its packings agree to 1 %).
    _copy(files, "1", "3", "series/max_settlement")
    _scale(files, "3", "series/max_settlement", 1.20)
    got = _verdicts(files, reading)["C7"]
    assert got.verdict == "not reproduced", got.ours
    assert "outside our prediction interval" in got.uncertainty and "pairs" in got.n


def test_pairing_removes_the_packings_shared_spread(files, reading):
    # Every case's settlement scaled by the same factor on a packing (a looser packing settles
    # more in every case): the paired change does not move, so C7 and C11 still decide.
    factors = (1.0, 0.6, 1.4, 0.8, 1.2)
    for case in ("1", "2", "3", "4", "5"):
        _per_packing(files, case, "series/max_settlement", factors)
    v = _verdicts(files, reading)
    assert v["C7"].verdict == "reproduced", v["C7"].ours
    assert v["C11"].verdict == "reproduced", v["C11"].ours
    assert "r = 1.00" in v["C7"].pair_correlation


def test_a_change_lost_in_the_pairs_noise_is_not_measurable_with_the_packings_to_decide(files, reading):
    # The largest opening's settlement scattered +-40 % packing by packing, independently of
    # the smallest's: +32 % and 0 both lie inside the change's intervals.
    _per_packing(files, "3", "series/max_settlement", (1.0, 0.62, 1.38, 0.7, 1.3))
    got = _verdicts(files, reading)["C7"]
    assert got.verdict == "not measurable", got.ours
    assert got.packings_to_decide and int(got.packings_to_decide) > 5, got.packings_to_decide


def test_one_packing_per_case_is_not_measurable(files, reading):
    one = {name: paths[:1] for name, paths in files["replicates"].items()}
    v = _verdicts(files, reading, one)
    for cid in ("C5", "C6", "C7", "C11", "C12", "C13"):
        assert v[cid].verdict == "not measurable", (cid, v[cid].ours)
    # a qualitative claim on one packing: 1 of 1 cannot exclude 1/2
    assert v["C2"].verdict == "not measurable" and v["C2"].packings_to_decide == "5", v["C2"].packings_to_decide


def _jam(f):
    # The opening arches at once: nothing leaves, the surface never moves.
    for k in ("id", "t", "mass", "x", "z", "kind"):
        data = f[f"removed/{k}"][()]
        del f[f"removed/{k}"]
        f["removed"].create_dataset(k, data=data[:0])
    for name in ("max_settlement", "removed_mass", "pit_width"):
        _set(f, f"series/{name}", 0.0 * f[f"series/{name}"][()])


def test_jammed_packing_is_left_out_of_its_pairs_and_counted(files, reading, tmp_path):
    # The largest opening jams at once on one packing: that pair is left out and counted,
    # the four flowing pairs decide.
    reps = list(files["replicates"]["3"])
    with h5py.File(reps[2], "r+") as f:
        _jam(f)
    assert Run(reps[2]).opening_jammed() and not Run(reps[1]).opening_jammed()
    v = _verdicts(files, reading)
    assert v["C7"].verdict == "reproduced", v["C7"].ours
    assert "4 pairs, 1 pair(s) with a jammed or missing member left out" in v["C7"].n, v["C7"].n
    rows = {r["case"]: r for r in jam_table(_study(files))}
    assert rows["3"]["jammed"] == 1 and rows["3"]["jammed_seeds"] == [3]


def test_c14_is_not_measurable_on_a_pit_still_widening_or_bounded_by_a_wall(files, reading):
    # Still widening to the run's end: the 30 deg cone deepens on after 1.1 s.
    def grow(f):
        x, s, t = f["surface/x"][()], f["surface/s"][()], f["series/t"][()]
        depth = s.max(axis=1) * (1 + np.clip(t - 1.1, 0, None))
        _set(f, "surface/s", np.clip(depth[:, None] - np.abs(x - fabricate.GEOM["pipe_x"])[None, :]
                                     * np.tan(np.radians(30.0)), 0, None))
    _edit(files, BASE, grow)
    got = _verdicts(files, reading)["C14"]
    assert got.verdict == "not measurable" and "still widens" in got.ours, got.ours

    # A finished 30 deg cone as wide as the box: its edge at the walls.
    def wide(f):
        x, s = f["surface/x"][()], f["surface/s"][()]
        depth = np.where(s.max(axis=1) > 0, 0.45, 0.0)
        _set(f, "surface/s", np.clip(depth[:, None] - np.abs(x - fabricate.GEOM["pipe_x"])[None, :]
                                     * np.tan(np.radians(30.0)), 0, None))
    _edit(files, BASE, wide)
    got = _verdicts(files, reading)["C14"]
    assert got.verdict == "not measurable" and "side wall" in got.ours, got.ours


def test_c6_a_bin_within_its_packings_noise_does_not_fail_it(files, reading):
    # One bin at R = 1 on the first packing, its packings spread 0.9-1.1 about 1: no gain
    # beyond its confidence interval, so no failure; the same bin at 1.1 on every packing fails.
    def bin40(factors):
        for p, k in zip(files["replicates"][BASE], factors):
            with h5py.File(p, "r+") as f:
                c, c0 = f["fabric/counts_domain"][()], f["fabric/counts0_domain"][()]
                c[:, 40] = np.round(k * c0[40])
                _set(f, "fabric/counts_domain", c)
    bin40((1.0, 0.9, 1.1, 0.95, 1.05))
    got = _verdicts(files, reading)["C6"]
    assert got.verdict == "reproduced" and "no 5-deg bin gains" in got.ours, got.ours
    bin40((1.1, 1.12, 1.08, 1.1, 1.1))
    got = _verdicts(files, reading)["C6"]
    assert got.verdict == "not reproduced" and "202.5" in got.ours, got.ours


def test_verdicts_at_three_reading_times_and_fragility(base):
    s = _study(base)
    claims = {c.id: c for c in evaluate(s) if c.horizon == "calibrated"}
    # The synthetic contact losses grow linearly with time: at 0.75x the horizon R_V, R_H are
    # only three quarters of the paper's changes, so C13 flips.
    assert claims["C13"].verdict_lo == "not reproduced" and claims["C13"].fragile == "fragile"
    assert claims["C7"].verdict_lo == claims["C7"].verdict_hi == "reproduced" and claims["C7"].fragile == "no"
    # Read late, 1.25x lies past the run's end: not known.
    late = {c.id: c for c in evaluate_at(s, Horizon("calibrated", 1.4, "test"))}
    assert late["C7"].verdict_hi.startswith("past the run's end") and late["C7"].fragile.startswith("unknown")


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
    _edit(files, BASE, lambda f: _set(f, "stress_fine/szz", np.broadcast_to(f["stress_fine/szz"][0],
                                                                            f["stress_fine/szz"].shape)))
    s = _study(files)
    assert [h.name for h in horizons(s)] == ["paper_steps"]
    # The previous rule (the recorded domain peak) still finds one.
    assert [h.name for h in horizons(s, "domain")] == ["calibrated", "paper_steps"]


def test_claims_at_an_early_horizon_shorter_than_the_smoothing_window(base):
    # A horizon a few samples in: every claim still answers (a verdict or "not measurable").
    for c in evaluate_at(_study(base), Horizon("probe", 0.06, "")):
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
