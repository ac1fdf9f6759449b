"""The time law fitted by collapsing whole curves, and the anchor's comparison with the
ladder's prediction, against synthetic runs whose exponent and limit are known."""
import math

import h5py
import numpy as np
import pytest

from leakdem.studies import anchor as anchor_mod
from leakdem.studies.time_law import fit_by_collapse


def _run(scale, alpha, jitter=1.0, settle_alpha=None, limit=(1000.0, 0.01), slope=(100.0, 0.002)):
    """Eroded mass and settlement growing in paper time t s^alpha at a rate linear in s."""
    t = np.linspace(0.0, 32.0 / scale ** 1.5, 321)
    rate_m = (limit[0] + slope[0] * (scale - 1.0)) * jitter
    rate_s = (limit[1] + slope[1] * (scale - 1.0)) * jitter
    sa = alpha if settle_alpha is None else settle_alpha
    return {"scale": float(scale), "jammed": False, "t_end": float(t[-1]),
            "curves": {"t": t, "removed_mass": rate_m * t * scale ** alpha,
                       "max_settlement": rate_s * (t * scale ** sa) ** 2}}


@pytest.mark.parametrize("alpha", [1.2, 1.5, 1.8])
def test_the_collapse_recovers_the_exponent_of_synthetic_runs(alpha):
    runs = [_run(s, alpha, jitter=j, slope=(0.0, 0.0)) for s in (5.0, 4.0, 3.0, 2.0) for j in (0.97, 1.0, 1.03)]
    for qs in (("removed_mass",), ("max_settlement",), ("removed_mass", "max_settlement")):
        f = fit_by_collapse(runs, qs, n_boot=20)
        assert f["alpha"] == pytest.approx(alpha, abs=0.011), qs
        assert f["se"] < 0.05
        assert f["spread_at"][format(f["alpha"], "g")] <= min(f["spread"]) + 1e-15


def test_the_collapse_gives_each_quantity_its_own_exponent_and_the_joint_one_between():
    runs = [_run(s, 1.5, settle_alpha=1.1, slope=(0.0, 0.0), jitter=j)
            for s in (4.0, 3.0, 2.0) for j in (0.98, 1.02)]
    fm = fit_by_collapse(runs, ("removed_mass",), n_boot=10)
    fs = fit_by_collapse(runs, ("max_settlement",), n_boot=10)
    fb = fit_by_collapse(runs, ("removed_mass", "max_settlement"), n_boot=10)
    assert fm["alpha"] == pytest.approx(1.5, abs=0.01)
    assert fs["alpha"] == pytest.approx(1.1, abs=0.01)
    assert 1.1 < fb["alpha"] < 1.5 and fb["spread_at"][format(fb["alpha"], "g")] > 0


def test_a_rate_that_grows_with_the_scale_reads_as_a_larger_exponent():
    # Not separable from the law: a rate 10 % higher per unit of s looks like s^(alpha + ~0.25).
    runs = [_run(s, 1.2) for s in (5.0, 4.0, 3.0, 2.0)]
    assert fit_by_collapse(runs, ("removed_mass",), n_boot=5)["alpha"] > 1.35


def test_the_coarse_rungs_can_be_left_out_and_too_few_rungs_give_no_fit():
    runs = [_run(s, 1.5, slope=(0.0, 0.0)) for s in (3.0, 2.5, 2.0)] + [_run(5.0, 1.0)]
    assert fit_by_collapse(runs, ("removed_mass",), n_boot=5, max_scale=3.0)["alpha"] == pytest.approx(1.5, abs=0.02)
    assert math.isnan(fit_by_collapse(runs[:2], ("removed_mass",), n_boot=5)["alpha"])


class _Curves:
    """Stands in for a case artefact: the series the anchor reads."""

    def __init__(self, t, mass, settle, peak):
        self._s = {"t": t, "removed_mass": mass, "max_settlement": settle, "peak": peak}

    def series(self, name):
        return self._s[name]


@pytest.fixture
def no_peak_rule(monkeypatch):
    from leakdem.report import horizon
    monkeypatch.setattr(horizon, "peak_series", lambda run, rule=None: run.series("peak"))


def _ladder_run(scale, alpha=1.5, jitter=1.0):
    """Eroded mass, settlement and peak in paper time, each linear in s with a known value at 1."""
    t = np.linspace(0.0, 32.0 / scale ** alpha, 641)
    tau = t * scale ** alpha
    f = (1.0 + 0.1 * (scale - 1.0)) * jitter
    r = _Curves(t, 300.0 * tau * f, 0.02 * tau * f, 60e3 * f + 0 * tau)
    return {"scale": float(scale), "jammed": False, "t_end": float(t[-1]), "_run": r}


def test_the_prediction_is_the_ladders_line_read_at_scale_one(no_peak_rule):
    runs = [_ladder_run(s, jitter=j) for s in (5.0, 3.0, 2.5, 2.0) for j in (0.98, 1.0, 1.02)]
    tau = np.array([1.0, 2.0, 4.0])
    p = anchor_mod.predict(runs, tau, 1.5)
    np.testing.assert_allclose(p["removed_mass"][0], 300.0 * tau, rtol=1e-9)
    np.testing.assert_allclose(p["max_settlement"][0], 0.02 * tau, rtol=1e-9)
    np.testing.assert_allclose(p["peak_szz"][0], 60e3, rtol=1e-9)
    assert p["removed_mass"][2][0] == [2.0, 2.5, 3.0]  # the finest three rungs
    assert np.all(p["removed_mass"][1] > 0)  # the packings' spread gives an uncertainty


def test_an_anchor_on_the_line_passes_and_one_off_it_fails(no_peak_rule, tmp_path):
    runs = [_ladder_run(s, jitter=j) for s in (4.0, 3.0, 2.5, 2.0) for j in (0.95, 1.0, 1.05)]
    t = np.linspace(0.0, 4.0, 81)
    on = _Curves(t, 300.0 * t, 0.02 * t, 60e3 + 0 * t)
    cmp = anchor_mod.compare(on, 1.0, runs, 3.0, {"Beverloo": 1.5})
    v = anchor_mod.write_anchor(cmp, tmp_path / "on", {"case": "2", "scale": 1.0, "finished": True,
                                                        "t_reached": 4.0, "duration": 4.0, "profile_scale": 3.0})
    assert v and all(ok for *_, ok in v.values())
    # the noise floor is the scale-3 packings' range over mean: 10 %
    assert {round(nf, 6) for *_, nf, _ in v.values()} == {0.1}
    off = _Curves(t, 1.3 * 300.0 * t, 0.02 * t, 60e3 + 0 * t)  # 30 % more eroded mass
    v2 = anchor_mod.write_anchor(anchor_mod.compare(off, 1.0, runs, 3.0, {"Beverloo": 1.5}), tmp_path / "off",
                                 {"case": "2", "scale": 1.0, "finished": False, "t_reached": 4.0, "duration": 4.0,
                                  "profile_scale": 3.0})
    mass = [x for k, x in v2.items() if k[2] == "removed_mass"]
    assert mass and all(x[-1] is False and x[3] == pytest.approx(0.3, rel=1e-6) for x in mass)
    assert all(x[-1] for k, x in v2.items() if k[2] != "removed_mass")
    text = (tmp_path / "off" / "anchor.md").read_text()
    assert "not finished" in text and "+30.0 %" in text and (tmp_path / "off" / "anchor.png").exists()
    # On the line at scale 1, every rung (s >= 2) lies above it: the anchor passes the line's
    # test and lies below every ladder run at every sample.
    n = len(cmp["tau"])
    on_text = (tmp_path / "on" / "anchor.md").read_text()
    assert f"- eroded mass: above every run at 0 of {n} samples, below every run at {n}." in on_text
    assert "## Onset of erosion" in text and "| 1 (anchor) | 1 |" in text
    # It names its run as every run output does: date, revision, machine and command.
    from leakdem.io import carried_provenance, run_output_fields
    assert carried_provenance(tmp_path / "off" / "anchor.md") == {**run_output_fields(), "command": "leakdem anchor"}
    assert carried_provenance(tmp_path / "off" / "anchor.png") == run_output_fields()


def test_an_unfinished_anchor_is_read_from_its_newest_checkpoint(tmp_path):
    from leakdem.scenes.case import CHECKPOINT_KIND
    work = tmp_path / "work"
    work.mkdir()
    for step, n in ((100, 3), (200, 5)):
        with h5py.File(work / f"checkpoint_{step:012d}.h5", "w") as f:
            f.attrs["kind"] = CHECKPOINT_KIND
            f.create_dataset("recorder/series/t", data=np.linspace(0, 0.1 * (n - 1), n))
    (work / "checkpoint_000000000300.h5").write_bytes(b"cut short")  # unreadable: skipped
    run, finished = anchor_mod.open_anchor(tmp_path / "missing.h5", work, {"geometry": {}})
    assert not finished and len(run.series("t")) == 5 and run.has("series/t")
    with pytest.raises(anchor_mod.Missing):
        anchor_mod.open_anchor(tmp_path / "missing.h5", tmp_path / "empty", {})


def test_the_envelope_counts_the_ladder_runs_at_or_above_the_anchor(no_peak_rule):
    runs = [_ladder_run(s, jitter=j) for s in (4.0, 3.0, 2.0) for j in (0.9, 1.0, 1.1)]
    runs.append({**_ladder_run(3.0, jitter=5.0), "jammed": True})  # counted apart: not in the range
    tau = np.array([1.0, 2.0, 40.0])  # no run reaches 40 paper s
    mass = np.array([300.0 * 1.25, 1.0, 0.0])  # above the largest run (1.1 x 1.3 at s 4: 1.43), below all
    env = anchor_mod.envelope({"removed_mass": mass, "max_settlement": 0.02 * tau, "peak_szz": 60e3 + 0 * tau},
                              runs, tau)
    m = env["removed_mass"]
    assert list(m["n"]) == [9, 9, 0] and math.isnan(m["lo"][2])
    assert m["lo"][0] == pytest.approx(300.0 * 0.9 * 1.1) and m["hi"][0] == pytest.approx(300.0 * 1.1 * 1.3)
    # 375 kg/m at 1 s: the runs at or above it are s 4 (1.3 x 0.9 .. 1.1: 351, 390, 429) and s 3 x 1.1 (396)
    assert m["at_or_above"][0] == 3 and m["at_or_above"][1] == 9
    np.testing.assert_allclose(m["rung_means"][2.0][:2], 300.0 * 1.1 * tau[:2])


class _Log(_Curves):
    """A run with a removal log: the onset is read from it, not from the coarse series."""

    def __init__(self, times, masses, kinds):
        t = np.linspace(0.0, 1.0, 3)
        super().__init__(t, 0 * t, 0 * t, 0 * t)
        self._d = {"removed/t": np.asarray(times, float), "removed/mass": np.asarray(masses, float),
                   "removed/kind": np.asarray(kinds)}

    def has(self, path):
        return path in self._d

    def data(self, path):
        return self._d[path]


def test_the_onset_is_read_from_the_removal_log_in_paper_time():
    # unsorted times, one grain that left the domain (kind 2) and does not count
    run = _Log([0.30, 0.10, 0.20, 0.05, 0.40], [60.0, 5.0, 50.0, 999.0, 200.0], [1, 1, 1, 2, 1])
    on = anchor_mod.onset(run, 4.0)  # paper time = scaled x 8
    assert on["first"] == pytest.approx(0.8)
    assert on[10.0] == pytest.approx(1.6)  # 5 + 50 >= 10 at t 0.2
    assert on[100.0] == pytest.approx(2.4)  # 115 at t 0.3
    assert on[300.0] == pytest.approx(3.2)  # 315 at t 0.4
    assert math.isnan(anchor_mod.onset(run, 4.0, masses=(1e4,))[1e4])
    # without a log: the first sample of the series at or above each mass
    t = np.linspace(0.0, 2.0, 21)
    on = anchor_mod.onset(_Curves(t, 100.0 * t, 0 * t, 0 * t), 1.0)
    assert on["first"] == pytest.approx(0.1) and on[100.0] == pytest.approx(1.0) and math.isnan(on[300.0])
