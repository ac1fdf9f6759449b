"""The model-reading study reads two results folders on the same packings side by side:
the baseline's state, its water against the orifice bound and every claim's verdict."""
from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

import fabricate
from leakdem import cli as leakdem_cli
from leakdem.errors import ConfigError
from leakdem.studies.model_reading import Variant, read_variants, water_table


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    a = tmp_path_factory.mktemp("variant_a")
    fabricate.make_study(a)
    b = tmp_path_factory.mktemp("variant_b")
    shutil.copytree(a, b, dirs_exist_ok=True)
    # The second reading's water: an inflow that runs past the orifice bound late.
    for p in (b / "cases").glob("*gwl4*.h5"):
        with h5py.File(p, "r+") as f:
            t = f["series/t"][()]
            for name, y in (("orifice_ratio", 0.2 + 2.0 * t / t[-1]), ("re_mean", 50 + 0 * t),
                            ("re_opening", 900 + 0 * t), ("top_head", 0.8 + 0 * t)):
                if f"series/{name}" in f:
                    del f[f"series/{name}"]
                f["series"].create_dataset(name, data=y)
    return a, b


def test_two_readings_side_by_side(folders, tmp_path):
    a, b = folders
    out = tmp_path / "model_reading.md"
    rc = leakdem_cli.main(["-q", "model-reading", "--variant", f"first={a}", "--variant", f"second={b}",
                           "--out", str(out)])
    assert rc == 0
    text = out.read_text()
    assert "| quantity | first | second |" in text and "- revision:" in text and "- command:" in text
    assert "higher shoulder at 1/3 of the horizon" in text and "calibrated horizon (s)" in text
    # Every claim of each reading; the second's late readings are past the orifice bound.
    assert "| C7 | reproduced | reproduced (past the bound) |" in text and "| C5z |" in text
    rows = water_table(read_variants([f"second={b}"])[0])
    ratio = {r["t_s"]: r["orifice_ratio"] for r in rows}
    assert ratio[0.25] == pytest.approx(0.2 + 2.0 * 0.25 / 1.5, rel=1e-6)
    assert (out.with_suffix(".csv")).exists()


def test_a_folder_without_the_baseline_is_refused(tmp_path):
    (tmp_path / "cases").mkdir()
    with pytest.raises(ConfigError, match="--variant"):
        Variant("empty", tmp_path)


def test_claims_compare_counts_the_agreeing_predictions(tmp_path):
    import csv as csv_
    from leakdem.studies.compare_claims import compare
    from leakdem.report.claims import COLUMNS

    def table(verdicts):
        rows = []
        for cid, v in verdicts.items():
            row = dict.fromkeys(COLUMNS, "")
            row.update(horizon="calibrated", kind="prediction", id=cid, claim=cid, verdict=v, t_s="2.5",
                       **{"verdict_0.75x": v, "verdict_1.25x": v})
            rows.append(row)
        return rows
    a = table({"C2": "reproduced", "C7": "not measurable", "C11": "not reproduced"})
    b = table({"C2": "reproduced", "C7": "reproduced", "C11": "not reproduced"})
    rows = compare(a, b)
    assert [r["agree"] for r in rows] == [True, False, True]
    for name, t in (("a.csv", a), ("b.csv", b)):
        with open(tmp_path / name, "w", newline="") as f:
            w = csv_.DictWriter(f, fieldnames=COLUMNS)
            w.writeheader()
            w.writerows(t)
    out = tmp_path / "cmp.md"
    assert leakdem_cli.main(["-q", "claims-compare", "--table", f"one={tmp_path / 'a.csv'}",
                             "--table", f"two={tmp_path / 'b.csv'}", "--out", str(out)]) == 0
    assert "**2 of 3 predictions get the same verdict**" in out.read_text()


def test_a_case_on_a_moved_pipe_is_read_around_that_pipe(tmp_path):
    # A case artefact keeps its geometry under the config's scene section (a bed or a
    # profile at the top): the run, the study and the claims' crown follow it.
    import json
    from leakdem.report.claims.core import geometry
    from leakdem.report.study import Run, Study, artefact_geometry
    p = fabricate.make_case(tmp_path / "W0.15_gwl4_r0.h5", "2", 0.15, 4.0, gwl_max=4.0)
    with h5py.File(p, "r+") as f:
        conf = json.loads(f.attrs["config_json"])
        geom = dict(conf.pop("geometry"), pipe_z=0.3)
        conf["scene"] = {"geometry": geom}
        f.attrs["config_json"] = json.dumps(conf)
    assert artefact_geometry(json.loads(h5py.File(p, "r").attrs["config_json"]))["pipe_z"] == 0.3
    assert Run(p, ["2"]).geometry()["pipe_z"] == 0.3
    g, crown = geometry(Study({"2": [p]}, None, None))
    assert g["pipe_z"] == 0.3 and crown == pytest.approx(0.3 + 0.5 * fabricate.GEOM["pipe_diameter"])
