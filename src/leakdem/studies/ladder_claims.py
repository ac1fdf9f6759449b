"""The claims down the particle-size ladder: which verdicts hold on the finest rungs and
at the extrapolation to the paper's disks, and which flip.

The ladder runs one case (the baseline), so only the claims that read the baseline alone
can be judged on each rung: C2 (the three stages), C4 (low above the defect, high at the
shoulders), C5 (the shoulder peak falls and moves down), C6 (contacts fall, most in the
horizontal sector), C14 (the pit's side-wall angle) and the horizon's anchor H. Each rung
is a study of its own packings (the replicates), read at its own calibrated horizon with
no discretisation error (the rung is the discretisation). The claims that compare cases
(C7-C13) need every case at the fine rungs and are not judged here.

At scale 1 the claims are judged on the ladder's extrapolated quantities where the paper
gives a number for the baseline: the shoulder stress at the horizon (C5's later value,
69 kPa), the peak above the pipe at the horizon (H's 66 kPa) and the contact retentions
(C6: R_H < R_V).
"""
from __future__ import annotations

import math
from pathlib import Path

__all__ = ["BASELINE_CLAIMS", "claims_by_rung", "write_ladder_claims"]

BASELINE_CLAIMS = ("C2", "C4", "C5", "C6", "C14", "H")
SHORT = {"reproduced": "yes", "not reproduced": "no", "not measurable": "n/m", "not applicable": "n/a"}


def claims_by_rung(runs_by_scale: dict, configs: dict, calibration=None) -> dict:
    """``{scale: {claim id: Claim, "_packings": n}}`` at each rung's own calibrated horizon.

    ``runs_by_scale``: ``{scale: [artefact, ...]}`` (the rung's packings, jammed ones
    included: the study counts them apart as the claims do); ``configs``: ``{scale:
    config}`` of the rung; ``calibration``: the calibration artefact (C14's model angle)."""
    from ..report.claims import Discretisation, evaluate
    from ..report.study import Study
    out = {}
    for s, paths in sorted(runs_by_scale.items(), reverse=True):
        study = Study({"2": [Path(p) for p in paths]}, config=configs[s], calibration=calibration)
        claims = evaluate(study, disc=Discretisation(), fragility=False)
        first = [c for c in claims if c.horizon == claims[0].horizon] if claims else []
        out[s] = {c.id: c for c in first if c.id in BASELINE_CLAIMS}
        out[s]["_packings"] = len(paths)
    return out


def _extrapolated_verdicts(summary: dict) -> dict:
    """``{claim id: (text, verdict)}`` of the claims judged on the values carried to scale 1."""
    e = summary["extrapolated"]
    out = {}

    def within(q, paper):
        v, u = e[q]["value"], e[q]["u"]
        if not (math.isfinite(v) and math.isfinite(u)):
            return "-", "not measurable"
        ok = abs(v - paper) <= u
        return (f"{v / 1e3:.1f} +- {u / 1e3:.1f} kPa against {paper / 1e3:.0f} kPa",
                "reproduced" if ok else "not reproduced")

    out["C5"] = within("shoulder_szz", 69e3)
    out["H"] = within("peak_szz", 66e3)
    rh, rv = e["R_H"], e["R_V"]
    if all(math.isfinite(x) for x in (rh["value"], rh["u"], rv["value"], rv["u"])):
        gap, u = rv["value"] - rh["value"], math.hypot(rh["u"], rv["u"])
        out["C6"] = (f"R_H {rh['value']:.3f} +- {rh['u']:.3f}, R_V {rv['value']:.3f} +- {rv['u']:.3f}",
                     "reproduced" if rh["value"] < 1 and gap > u else "not measurable" if abs(gap) <= u
                     else "not reproduced")
    return out


def write_ladder_claims(by_rung: dict, summary: dict, path, profile_scale: float) -> str:
    """ladder_claims.md: the baseline claims' verdicts per rung and at scale 1."""
    scales = sorted(by_rung, reverse=True)
    fine = [s for s in sorted(by_rung)[:2]]
    extra = _extrapolated_verdicts(summary)
    import sys

    from ..io import run_output_header
    from .ladder import _command
    L = ["# The claims down the ladder", "", *run_output_header(_command(sys.argv)),
         "The baseline claims judged on each rung's own packings at its own calibrated horizon (no "
         "discretisation error: the rung is the discretisation); yes / no / n/m (not measurable). The claims "
         "that compare cases (C7-C13) need every case at the fine rungs and are not judged here. "
         f"'Flips' (only between measured verdicts) compares the two finest rungs ({', '.join(format(s, 'g') for s in fine)}) with the profile's "
         f"scale {profile_scale:g}. At scale 1: the ladder's extrapolated quantities against the paper's baseline "
         "numbers, where the paper gives one.", "",
         "| claim | " + " | ".join(f"scale {s:g}" + (" (profile)" if math.isclose(s, profile_scale) else "")
                                 + f" ({by_rung[s]['_packings']} packings)" for s in scales) + " | flips at the finest rungs | at scale 1 |",
         "|---|" + "---|" * (len(scales) + 2)]
    for cid in BASELINE_CLAIMS:
        cells, verdicts = [], {}
        for s in scales:
            c = by_rung[s].get(cid)
            verdicts[s] = c.verdict if c is not None else ""
            cells.append(SHORT.get(verdicts[s], "-"))
        prof = min(scales, key=lambda s: abs(s - profile_scale))
        judged = ("reproduced", "not reproduced")  # a rung too thin to measure does not flip a verdict
        flips = [f"{s:g}" for s in fine if verdicts.get(s) in judged and verdicts.get(prof) in judged
                 and verdicts[s] != verdicts[prof]]
        ex = extra.get(cid)
        L.append(f"| {cid} | " + " | ".join(cells) + f" | {'yes (' + ', '.join(flips) + ')' if flips else 'no'} | "
                 + (f"{SHORT[ex[1]]}: {ex[0]}" if ex else "-") + " |")
    L += ["", "What each rung measured (its claims' own words, at its calibrated horizon):", ""]
    for s in scales:
        L.append(f"- **scale {s:g}**")
        for cid in BASELINE_CLAIMS:
            c = by_rung[s].get(cid)
            if c is not None:
                L.append(f"  - {cid} ({c.verdict}, t = {c.t_s:.3g} s): {c.ours}")
    text = "\n".join(L) + "\n"
    Path(path).write_text(text)
    return text
