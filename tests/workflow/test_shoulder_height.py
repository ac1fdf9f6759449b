"""The shoulder-height study (leakdem.studies.shoulder_height) finds shoulders where a
fabricated case plants them: 1.2 pipe diameters above the crown at the start, 0.5 at the
calibrated horizon (fabricate.shoulder_height), read from C5's own circles."""
import numpy as np
import pytest

import fabricate


def _study():
    from leakdem.studies import shoulder_height
    return shoulder_height


def test_the_planted_shoulder_heights_are_found_in_each_reading(tmp_path):
    from leakdem.report.study import Run
    sh = _study()
    path = fabricate.make_case(tmp_path / "case.h5", "2", 0.15, 4.0)
    run = Run(path)
    (_, t0), (_, t1), (_, t2), (_, th) = sh.readings(run)
    g = fabricate.GEOM
    D, crown = g["pipe_diameter"], g["pipe_z"] + 0.5 * g["pipe_diameter"]
    cell = 0.1 * D
    for t in (t0, th):
        planted = (fabricate.shoulder_height(t, 0.1 * 1.5, th, crown, D) - crown) / D
        p = sh.profile(run, t)
        # the circle rows are a tenth of D apart: a height is known to half a row
        assert p["max"][1] == pytest.approx(planted, abs=0.5 * cell / D + 1e-9)
        # the planted shoulder is a plateau of one value 0.35 D high each side of its centre
        # over an overburden falling with height: its excess peaks on the plateau, not at the centre
        assert abs(p["excess"][1] - planted) <= 0.35 + 1e-9 and p["excess"][1] >= p["max"][1]
    assert sh.profile(run, th)["max"][1] < sh.profile(run, t0)["max"][1]  # moves down, as planted


def test_the_table_says_how_many_readings_reach_the_papers_height(tmp_path):
    sh = _study()
    path = fabricate.make_case(tmp_path / "case.h5", "2", 0.15, 4.0)
    out = tmp_path / "sh.md"
    assert sh.main([str(path), "--out", str(out)]) == 0
    text = out.read_text()
    assert text.count("| case |") == 4  # the start and three readings
    heights = [float(line.split("|")[6]) for line in text.splitlines() if line.startswith("| case |")][1:]
    n_high = sum(h >= 0.75 for h in heights)
    assert f"{n_high} at 0.75 D or higher." in text and 0 < n_high < 3
    assert np.all(np.diff(heights) <= 1e-9)  # 1/3, 2/3, horizon: down
