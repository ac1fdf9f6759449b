"""The baseline claims down the ladder: a verdict flips only between measured verdicts, and
the claims read at scale 1 compare the extrapolated values with the paper's numbers."""
import math

from leakdem.report.claims.core import Claim
from leakdem.studies.ladder_claims import BASELINE_CLAIMS, write_ladder_claims


def _rung(verdicts, t=2.0, n=3):
    out = {cid: Claim(cid, "", "", "", verdict=verdicts.get(cid, "not measurable"), ours="x", t_s=t)
           for cid in BASELINE_CLAIMS}
    out["_packings"] = n
    return out


def _summary(shoulder=(69e3, 5e3), peak=(50e3, 5e3), rh=(0.77, 0.05), rv=(1.04, 0.05)):
    e = {q: {"value": v, "u": u} for q, (v, u) in
         {"shoulder_szz": shoulder, "peak_szz": peak, "R_H": rh, "R_V": rv}.items()}
    return {"extrapolated": e}


def _row(text, cid):
    return next(line for line in text.splitlines() if line.startswith(f"| {cid} |")).split(" | ")


def test_flips_are_counted_between_measured_verdicts_only(tmp_path):
    by = {3.0: _rung({"C4": "reproduced", "C5": "not reproduced", "C6": "not reproduced"}),
          2.5: _rung({"C4": "not reproduced", "C5": "not measurable", "C6": "not reproduced"}, n=2),
          2.0: _rung({"C4": "reproduced", "C5": "not measurable", "C6": "reproduced"}, n=1)}
    text = write_ladder_claims(by, _summary(), tmp_path / "c.md", 3.0)
    assert _row(text, "C4")[-2] == "yes (2.5)"
    assert _row(text, "C5")[-2] == "no"  # n/m on the fine rungs is not a flip
    assert _row(text, "C6")[-2] == "yes (2)"
    assert "(1 packings)" in text and "scale 3 (profile)" in text


def test_scale_one_verdicts_are_the_extrapolations_against_the_paper(tmp_path):
    by = {3.0: _rung({}), 2.5: _rung({}), 2.0: _rung({})}
    text = write_ladder_claims(by, _summary(shoulder=(66e3, 5e3), peak=(50e3, 5e3)), tmp_path / "c.md", 3.0)
    assert _row(text, "C5")[-1].startswith("yes: 66.0 +- 5.0 kPa against 69 kPa")
    assert _row(text, "H")[-1].startswith("no: 50.0 +- 5.0 kPa against 66 kPa")
    assert _row(text, "C6")[-1].startswith("yes: R_H 0.770")
    # retentions whose gap is inside their uncertainty: not measurable
    text = write_ladder_claims(by, _summary(rh=(0.9, 0.1), rv=(0.95, 0.1)), tmp_path / "d.md", 3.0)
    assert _row(text, "C6")[-1].startswith("n/m")
    text = write_ladder_claims(by, _summary(shoulder=(math.nan, math.nan)), tmp_path / "e.md", 3.0)
    assert _row(text, "C5")[-1].startswith("n/m: -")
