"""The case recorder's one table of series and units: every recorded series has its unit
from the table, and a series or snapshot dataset the table does not know is refused
instead of silently getting "m"."""
from __future__ import annotations

import h5py
import numpy as np
import pytest

from leakdem.scenes.recorder import SERIES, SNAPSHOT_UNITS, Recorder, series_unit, snapshot_unit


def test_the_table_names_a_unit_and_a_meaning_for_every_series():
    assert len(SERIES) == 30 and list(SERIES)[:3] == ["t", "step", "paper_step"]
    for name, (unit, meaning) in SERIES.items():
        assert unit and meaning, name
    assert series_unit("peak_szz") == "Pa" and series_unit("kinetic_energy") == "J/m"
    assert series_unit("inflow") == "m^2/s" and series_unit("max_settlement") == "m"
    assert series_unit("re_mean") == "1" and series_unit("top_head") == "m"
    assert snapshot_unit("fn") == "N/m" and snapshot_unit("vx") == "m/s"


def test_an_unknown_series_is_refused():
    with pytest.raises(KeyError, match="no time series 'heave'"):
        series_unit("heave")
    with pytest.raises(KeyError, match="no snapshot dataset 'pressure'"):
        snapshot_unit("pressure")


def test_the_recorder_refuses_to_write_a_series_the_table_lacks(tmp_path):
    rec = Recorder.__new__(Recorder)
    rec.series = {k: [0.0] for k in SERIES}
    rec.series["heave"] = [0.1]
    with h5py.File(tmp_path / "x.h5", "w") as f:
        with pytest.raises(KeyError, match="heave"):
            rec.write(f)


def test_snapshot_units_cover_what_a_snapshot_holds():
    # the keys Recorder._snapshot stores (see scenes/recorder.py)
    keys = {"x", "z", "r", "ux", "uz", "vx", "vz", "layer", "ci_x", "ci_z", "cj_x", "cj_z", "fn", "sx", "sz",
            "szz", "particle_sxx", "particle_szz", "particle_sxz", "vertices", "triangles", "head", "gradient",
            "porosity_cells"}
    assert keys == set(SNAPSHOT_UNITS)
    assert np.all([isinstance(v, str) and v for v in SNAPSHOT_UNITS.values()])
