"""The paper's peak: measurement circles above the pipe from the fine stress map (the
horizon's default rule), the coarse map for older artefacts, and where the peak lies."""
from __future__ import annotations

import math
import shutil

import h5py
import numpy as np
import pytest

import fabricate
from leakdem.report.claims import write_peak_location, zone_of
from leakdem.report.horizon import (Horizon, above_pipe_peak, calibrated_horizon, horizons_by_rule, peak_series,
                                    peak_window)
from leakdem.report.study import Run, Study

G = fabricate.GEOM
PAPER = {"width": 8.0, "height": 4.0, "pipe_x": 4.0, "pipe_z": 1.0, "pipe_diameter": 1.0}


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    return fabricate.make_case(tmp_path_factory.mktemp("peak") / "W0.15_gwl4_r0.h5", "2", 0.15, 4.0, gwl_max=4.0)


def test_the_window_is_stated_in_pipe_diameters(case):
    w = peak_window(Run(case))
    D = G["pipe_diameter"]
    crown = G["pipe_z"] + 0.5 * D
    # radius 0.2 D (0.2 m for the paper's 1 m pipe), 2.5 D either side (Figure 11's window),
    # from the crown to one radius below the surface
    assert (w.radius, w.half_width, w.x_axis) == pytest.approx((0.2 * D, 2.5 * D, G["pipe_x"]))
    assert (w.z_min, w.z_max) == pytest.approx((crown, G["height"] - 0.2 * D))
    assert "circles of radius 0.04 m" in w.describe()


def test_the_above_pipe_peak_is_the_fabricated_shoulder_and_fixes_the_same_horizon(case):
    r = Run(case)
    pk, w, note = above_pipe_peak(r)
    assert note == ""
    assert pk.value == pytest.approx(r.series("peak_szz"), rel=1e-4)   # the right shoulder reads the series
    assert np.all(pk.x > w.x_axis) and np.all(pk.z >= w.z_min)
    h_new, h_old = calibrated_horizon([r]), calibrated_horizon([r], rule="domain")
    assert h_new.peak_rule == "above_pipe" and h_new.t == pytest.approx(h_old.t, rel=1e-3)


def _hot_haunch(path, value=150e3):
    """A hot spot beside the pipe below its springline (where our runs' domain peak lies)."""
    with h5py.File(path, "r+") as f:
        x, z, m = f["stress_fine/x"][()], f["stress_fine/z"][()], f["stress_fine/szz"][()]
        X, Z = np.meshgrid(x, z)
        spot = (np.abs(X - (G["pipe_x"] - 0.2)) <= 0.07) & (np.abs(Z - 0.2) <= 0.07)
        m[:, spot] = value * (1 - 1e-3 * np.arange(m.shape[0]))[:, None]
        f["stress_fine/szz"][...] = m


def test_a_hotter_haunch_does_not_move_the_papers_peak(case, tmp_path):
    p = tmp_path / "haunch.h5"
    shutil.copy(case, p)
    _hot_haunch(p)
    r0, r = Run(case), Run(p)
    assert peak_series(r, "above_pipe") == pytest.approx(peak_series(r0, "above_pipe"))
    # The whole box on circles finds the haunch; the above-pipe peak stays at the shoulders.
    study = Study({"2": [p]}, None, None)
    md = write_peak_location(study, tmp_path / "peak_location.md").read_text()
    rows = {line.split(" | ")[2]: line for line in md.splitlines() if line.startswith("| 2 = ") or line.startswith("| 2 |")}
    cols = ["haunch", "flank", "shoulders"]
    head = next(line for line in md.splitlines() if line.startswith("| case |")).strip("|").split(" | ")
    def share(line, zone):
        return float(line.strip("|").split(" | ")[head.index(zone)].strip() or "nan")
    assert share(rows["circles, whole box"], "haunch") == 100
    assert share(rows["circles above the pipe"], "shoulders") == 100
    assert all(c in head for c in cols)
    assert "| above_pipe (default) |" in md and "| domain |" in md


def test_an_artefact_without_the_fine_map_is_read_on_its_stress_cells_with_a_note(tmp_path):
    p = fabricate.make_case(tmp_path / "old.h5", "2", 0.15, 4.0, gwl_max=4.0, fine=False)
    pk, w, note = above_pipe_peak(Run(p))
    assert "has no fine stress map (stress_fine): read on its 0.1 m stress cells instead" in note
    assert np.isfinite(pk.value).all()
    assert "no fine stress map" in calibrated_horizon([Run(p)]).rule


def test_both_horizons_are_stated(case):
    by = horizons_by_rule(Study({"2": [case]}, None, None))
    assert set(by) == {"above_pipe", "domain"} and all(isinstance(h, Horizon) for h in by.values())


@pytest.mark.parametrize("x,z,zone", [
    (3.0, 0.6, "haunch"), (5.2, 0.6, "haunch"),      # beside the pipe's lower half: where our runs' peak lay
    (4.6, 1.2, "flank"), (4.0, 0.2, "below invert"),
    (4.5, 2.5, "shoulders"), (6.4, 1.6, "shoulders"),
    (0.5, 2.0, "side wall"), (7.2, 0.6, "side wall"),
    (4.0, 3.8, "surface"), (1.2, 2.5, "far field")])
def test_zones_on_the_papers_scene(x, z, zone):
    assert zone_of(np.array([x]), np.array([z]), PAPER, 4.0, 4.0)[0] == zone
    assert zone_of(np.array([math.nan]), np.array([z]), PAPER, 4.0, 4.0)[0] == ""
