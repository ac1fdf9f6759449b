"""``leakdem verify --quick``: the gallery runs, writes its table and plots, and every
row carries a measured value, a reference and a tolerance; the quick setting passes
wherever its tolerance is meaningful (``QUICK_INDICATIVE`` of a scene lists the rows
whose quick run is too short or too small for its band, and why)."""
import csv
import math

import pytest

from leakdem.cli import main
from leakdem.errors import ConfigError
from leakdem.verify import SCENES, Row, run_gallery, scene_module, write_table


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    assert main(["-q", "verify", "--quick", "--out", str(out)]) == 0
    with open(out / "verify.csv") as f:
        rows = list(csv.DictReader(f))
    return out, rows


def test_table_and_plots_are_written(quick):
    out, rows = quick
    assert (out / "verify.md").read_text().startswith("# leakdem verify (quick setting, seed 1)")
    assert {r["scene"] for r in rows} == set(SCENES)
    for name in SCENES:
        assert (out / f"{name}.png").stat().st_size > 1000, name


def test_every_row_has_measured_reference_and_tolerance(quick):
    _, rows = quick
    for r in rows:
        assert r["reference"].strip() and r["tolerance"].strip() and r["source"].strip(), r
        assert r["passed"] in ("pass", "FAIL")
        assert math.isfinite(float(r["measured"])), r


def test_quick_settings_pass_where_their_band_is_meaningful(quick):
    _, rows = quick
    indicative = {(name, q) for name in SCENES for q in getattr(scene_module(name), "QUICK_INDICATIVE", ())}
    failed = [(r["scene"], r["quantity"], r["measured"]) for r in rows
              if r["passed"] != "pass" and not any(r["scene"] == s and r["quantity"].startswith(q)
                                                     for s, q in indicative)]
    assert not failed, failed


def test_bad_input_is_refused_before_any_work(tmp_path, caplog):
    assert main(["verify", "--scenes", "restitution,nope", "--out", str(tmp_path / "v")]) == 2
    assert "verify.scene = 'nope'" in caplog.text and "restitution" in caplog.text
    assert not (tmp_path / "v").exists()
    with pytest.raises(ConfigError, match="verify.seed"):
        run_gallery(tmp_path / "w", scenes=["restitution"], seed="one")
    with pytest.raises(ValueError, match="reference is empty"):
        Row("s", "q", 1.0, " ", "1 %", "-", True, "src")


def test_table_writer_keeps_the_verdict(tmp_path):
    rows = [Row("s", "a | b", 1.5, "1", "1 %", "-", False, "law"), Row("s", "c", 2.0, "2", "1 %", "-", True, "law")]
    csv_path, md = write_table(rows, tmp_path)
    text = md.read_text()
    assert "a \\| b" in text and "**FAIL**" in text and "| pass |" in text
    with open(csv_path) as f:
        assert [r["passed"] for r in csv.DictReader(f)] == ["FAIL", "pass"]
