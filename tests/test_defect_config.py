"""The defect's position as config: each bad value refused by its key before any work,
deterministic names, crown cases unchanged."""
import copy

import pytest

from leakdem.config import CaseSpec, RunConfig
from leakdem.errors import ConfigError
from leakdem.naming import KEY_PATTERN, case_key, parse_case_key, sweep_case_name

CASE = {"defect_width": 0.15, "gwl": 4.0}

BAD = [
    ({"cases": {"s": {**CASE, "defect_angle": 181.0}}}, "cases.s.defect_angle"),
    ({"cases": {"s": {**CASE, "defect_angle": -200}}}, "cases.s.defect_angle"),
    ({"cases": {"s": {**CASE, "defect_angle": "shoulder"}}}, "cases.s.defect_angle"),
    ({"cases": {"s": {**CASE, "defect_angle": float("nan")}}}, "cases.s.defect_angle"),
    ({"cases": {"s": {**CASE, "extra_defects": 45}}}, "cases.s.extra_defects"),
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.15, "angle": 270}]}}}, "cases.s.extra_defects"),
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.0, "angle": 90}]}}}, "cases.s.extra_defects"),
    ({"cases": {"s": {**CASE, "extra_defects": [{"angle": 90}]}}}, "cases.s.extra_defects"),
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.1, "angle": 90, "depth": 1}]}}}, "cases.s.extra_defects"),
    # overlapping the main opening (5 deg apart, half angles 8.6 deg each)
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.15, "angle": 5}]}}}, "cases.s.extra_defects"),
    # wider than the pipe once scaled, and narrower than the smallest disk
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.3, "angle": 180}]}}, "particles": {"particle_scale": 4}},
     "cases.s.extra_defects"),
    ({"cases": {"s": {**CASE, "extra_defects": [{"width": 0.001, "angle": 180}]}}}, "cases.s.extra_defects"),
    ({"sweep": {"defect_widths": [0.15], "gwls": [4.0], "defect_angles": [190.0]}}, "sweep.defect_angles"),
    ({"sweep": {"defect_widths": [0.15], "gwls": [4.0], "defect_angles": [180.0, -180.0]}}, "sweep.defect_angles"),
    ({"sweep": {"defect_widths": [0.15], "gwls": [4.0], "defect_angles": 45}}, "sweep.defect_angles"),
    ({"sweep": {"defect_angles": [45.0]}}, "sweep.defect_angles"),
]


@pytest.mark.parametrize("patch, key", BAD, ids=[f"{k}-{i}" for i, (_, k) in enumerate(BAD)])
def test_bad_defect_values_are_refused_by_their_key(patch, key):
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(copy.deepcopy(patch))
    assert err.value.key == key
    assert "expected" in str(err.value)


def test_good_defects_build_and_scale_with_the_particles():
    run = RunConfig.from_dict({"particles": {"particle_scale": 2},
                               "cases": {"s": {**CASE, "defect_angle": 45,
                                               "extra_defects": [{"width": 0.1, "angle": -180}]}}})
    c = run.cases["s"]
    assert c.defects() == [(0.15, 45.0), (0.1, 180.0)]  # -180 is spelt 180
    assert run.openings(c) == [(0.3, 45.0), (0.2, 180.0)]
    sp = run.case_seepage_params("s")
    assert sp.defects == ((0.3, 45.0), (0.2, 180.0))
    # A crown case hands the seepage model no positions: the mesh it always had.
    assert RunConfig.from_dict({"cases": {"c": CASE}}).case_seepage_params("c").defects == ()


def test_names_are_deterministic_and_a_crown_case_keeps_its_key():
    assert case_key(CaseSpec(0.15, 4.0)) == "W0.15_gwl4_r0" == case_key(CASE)
    assert case_key(CaseSpec(0.15, 4.0, defect_angle=45.0), 2) == "W0.15a45_gwl4_r2"
    two = CaseSpec(0.15, 4.0, defect_angle=-45.0, extra_defects=({"width": 0.13, "angle": 180},))
    key = case_key(two)
    assert key == "W0.15a-45+W0.13a180_gwl4_r0"
    import re
    assert re.fullmatch(KEY_PATTERN, key)
    back = parse_case_key(key)
    assert CaseSpec(back["defect_width"], back["gwl"], back["defect_angle"], tuple(back["extra_defects"])) == two
    assert sweep_case_name(0.15, 4.0) == "sweep_W0.15_gwl4"
    assert sweep_case_name(0.15, 4.0, 45.0) == "sweep_W0.15a45_gwl4"
    run = RunConfig.from_dict({"sweep": {"defect_widths": [0.13, 0.15], "gwls": [4.0], "defect_angles": [0, 45]}})
    assert list(run.sweep_cases()) == ["sweep_W0.13_gwl4", "sweep_W0.13a45_gwl4", "sweep_W0.15_gwl4",
                                       "sweep_W0.15a45_gwl4"]
    assert run.sweep_cases()["sweep_W0.15a45_gwl4"].defect_angle == 45.0


def test_a_record_without_the_new_keys_is_no_change():
    # A results folder written before defects had positions: its cases lack defect_angle
    # and extra_defects; a profile that gives them their defaults is the same settings.
    from leakdem.profiles import schema_defaults, settings_differences
    sweep = {"defect_widths": [], "gwls": [], "replicates": 1}
    old = {"profile": "p", "cases": {"2": {"defect_width": 0.15, "gwl": 4.0}}, "sweep": sweep}
    new = {"profile": "p", "cases": {"2": {"defect_width": 0.15, "gwl": 4.0, "defect_angle": 0.0,
                                           "extra_defects": []}},
           "sweep": {**sweep, "defect_angles": []}}
    assert settings_differences(old, new, defaults=schema_defaults()) == []
    moved = copy.deepcopy(new)
    moved["cases"]["2"]["defect_angle"] = 45.0
    assert [d[0] for d in settings_differences(old, moved, defaults=schema_defaults())] == ["cases.2.defect_angle"]
