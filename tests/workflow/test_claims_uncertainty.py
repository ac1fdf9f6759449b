"""Our own uncertainty (leakdem.report.claims.uncertainty): the ladder's table, bands of one
case and of a change between two, and the verdict rule they feed."""
import math

import pytest

from leakdem.errors import ConfigError
from leakdem.report.claims import Band, Discretisation
from leakdem.report.claims.uncertainty import change, single


def test_the_ladders_table_is_read_and_checked(tmp_path):
    p = tmp_path / "discretisation.csv"
    p.write_text("quantity,rel_error,source\nmax_settlement,0.08,ladder\nhorizon,0.1,ladder\n")
    d = Discretisation.from_csv(p)
    assert d.get("max_settlement") == 0.08 and d.get("R_H") is None
    assert d.note("max_settlement") == "discretisation 8.0 % (ladder)"
    assert d.note("R_H") == "discretisation error unmeasured (R_H not in discretisation.csv)"
    assert Discretisation().note("R_H") == "discretisation error unmeasured"
    for bad in ("settlement,0.1,x", "R_H,-0.1,x", "R_H,five,x"):
        p.write_text("quantity,rel_error,source\n" + bad + "\n")
        with pytest.raises(ConfigError):
            Discretisation.from_csv(p)
    with pytest.raises(ConfigError):
        Discretisation.from_csv(tmp_path / "absent.csv")


def test_bands_combine_the_replicates_and_the_discretisation_in_quadrature():
    d = Discretisation({"max_settlement": 0.04, "peak_szz": 0.03})
    b = single(70e3, 0.04, "", d, "peak_szz", own=True)
    assert b.u == pytest.approx(70e3 * 0.05) and b.contains(73.4e3) and not b.contains(73.6e3)
    # a change between two cases: sqrt(2) x the spread, the discretisation once
    c = change(0.32, 0.03, "", d, "max_settlement")
    assert c.u == pytest.approx(1.32 * math.sqrt(2 * 0.03 ** 2 + 0.04 ** 2))
    assert c.signed() and not change(0.02, 0.03, "", d, "max_settlement").signed()
    # no replicate spread: no band, nothing can be judged
    n = single(70e3, None, "replicate spread not measured", Discretisation(), "peak_szz")
    assert not n.measured and not n.contains(70e3) and "not measured" in n.note
    assert Band(0.32, 0.093, "x").text(100, "%", sign=True) == "+32.0 +- 9.3 % (x)"
