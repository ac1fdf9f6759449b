"""Measurements follow the defect: the region "above the defect", the pit's axis, the
fabric window, and which claims apply to a case with an opening away from the crown."""
import json
import math
import shutil

import h5py
import numpy as np
import pytest

from leakdem import defects
from leakdem.report.claims import defect_table, evaluate, write_markdown
from leakdem.report.horizon import horizons
from leakdem.report.study import Study

import fabricate

XC, ZC, R = 4.0, 1.0, 0.5


@pytest.mark.parametrize("angle", [0.0, 30.0, 45.0, -45.0, 90.0])
def test_above_the_defect_is_the_column_over_its_mouth(angle):
    # Analytic: the mouth is at (xc + R sin a, zc + R cos a); the region is the column of
    # half width w over it, outside the pipe.
    xm, zm = XC + R * math.sin(math.radians(angle)), ZC + R * math.cos(math.radians(angle))
    assert defects.defect_axis(XC, ZC, R, angle) == pytest.approx((xm, zm), abs=1e-12)
    w = 0.1
    xs, zs = np.meshgrid(np.linspace(2.0, 6.0, 401), np.linspace(0.0, 4.0, 401))
    m = defects.above_defect_mask(xs, zs, XC, ZC, R, angle, w)
    assert m.any()
    assert np.all(np.abs(xs[m] - xm) <= w + 1e-12) and np.all(zs[m] >= zm - 1e-12)
    assert np.all(np.hypot(xs[m] - XC, zs[m] - ZC) > R)
    # it moves with the angle: its centre is the mouth's x
    assert np.mean(xs[m]) == pytest.approx(xm, abs=0.011)
    assert defects.above_opening_applies(angle) == (abs(angle) < 90.0)


def test_an_opening_facing_down_measures_from_the_crown_and_has_no_soil_above():
    assert defects.defect_axis(XC, ZC, R, 180.0) == (XC, ZC + R)
    assert not defects.above_opening_applies(180.0) and not defects.above_opening_applies(-135.0)


def test_the_figure11_window_follows_the_pipe():
    # The paper's window for its 1 m pipe at (4, 1) in 8 x 4 m: x 1.5-6.5, z 0.5-3.5.
    assert defects.figure11_window(8.0, 4.0, 4.0, 1.0, 1.0) == (1.5, 6.5, 0.5, 3.5)
    # A 0.6 m pipe deeper and to the left: 2.5 D either side, invert to 3 D above it.
    assert defects.figure11_window(8.0, 4.0, 3.0, 1.5, 0.6) == pytest.approx((1.5, 4.5, 1.2, 3.0))
    # clipped to the box
    assert defects.figure11_window(4.0, 2.0, 1.0, 0.6, 1.0) == pytest.approx((0.0, 3.5, 0.1, 2.0))


@pytest.fixture(scope="module")
def study_files(tmp_path_factory):
    root = tmp_path_factory.mktemp("defects")
    base = fabricate.make_study(root)
    # Two cases with the baseline's opening and water level but the opening elsewhere:
    # at the right shoulder and at the invert.
    extra = {}
    for name, angle in (("shoulder", 45.0), ("invert", 180.0)):
        p = root / "cases" / f"W0.15a{angle:g}_gwl4_r0.h5"
        shutil.copy(base["cases"]["2"], p)
        with h5py.File(p, "r+") as f:
            f.attrs["defect_angle"] = angle
            f.attrs["defects_json"] = json.dumps([[float(f.attrs["defect_width"]), angle]])
        extra[name] = p
    return base, extra


def _study(base, extra=None):
    cases = {k: [v] for k, v in base["cases"].items()}
    cases.update({k: [v] for k, v in (extra or {}).items()})
    return Study(cases, base["bed"], base["shear"], calibration=base["calibration"])


def test_defect_cases_stay_out_of_the_papers_claims(study_files):
    base, extra = study_files
    plain, mixed = _study(base), _study(base, extra)
    assert mixed.baseline().path == plain.baseline().path and mixed.baseline().crown_only
    assert [r.path for r in mixed.w_series()] == [r.path for r in plain.w_series()]
    assert [r.path for r in mixed.gwl_series()] == [r.path for r in plain.gwl_series()]
    a, b = evaluate(plain), evaluate(mixed)
    assert [(c.id, c.horizon, c.verdict, c.ours) for c in a] == [(c.id, c.horizon, c.verdict, c.ours) for c in b]


def test_claims_on_a_defect_case_are_read_on_its_geometry_or_not_applicable(study_files, tmp_path):
    base, extra = study_files
    st = _study(base, extra)
    h = {x.name: x for x in horizons(st)}["calibrated"]
    rows = {r["case"]: r for r in defect_table(st, h)}
    g = st.geometry()
    rp = 0.5 * g["pipe_diameter"]
    sh, inv = rows["shoulder"], rows["invert"]
    assert sh["defect_axis_x_m"] == pytest.approx(g["pipe_x"] + rp * math.sqrt(0.5))
    assert inv["defect_axis_x_m"] == pytest.approx(g["pipe_x"])
    # The pit's offsets are measured from the pipe axis and from the defect's vertical.
    assert sh["pit_offset_pipe_m"] - sh["pit_offset_defect_m"] == pytest.approx(rp * math.sqrt(0.5))
    # C4 reads the stress above the shoulder's mouth; at the invert it does not apply.
    assert sh["claims"]["C4"].verdict != "not applicable"
    assert inv["claims"]["C4"].verdict == "not applicable" and "180 deg" in inv["claims"]["C4"].ours
    for cid in ("C5", "C7", "C8", "C9", "C10", "C11", "C12", "C13"):
        assert sh["claims"][cid].verdict == "not applicable", cid
    md = write_markdown(evaluate(st), tmp_path / "claims.md", study=st).read_text()
    assert "Cases with openings away from the crown" in md
    assert "| invert | C4 | not applicable: the opening is 180 deg from the crown" in md


def test_without_a_crown_case_the_papers_claims_are_not_applicable(study_files):
    base, extra = study_files
    st = Study({k: [v] for k, v in extra.items()}, base["bed"], base["shear"], calibration=base["calibration"])
    claims = evaluate(st)
    case_claims = [c for c in claims if c.id not in ("C1", "C3")]
    assert case_claims and all(c.verdict == "not applicable" for c in case_claims)
    assert "no case has the paper's one opening at the crown" in case_claims[0].ours
