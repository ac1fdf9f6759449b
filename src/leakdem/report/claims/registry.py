"""The claims in order, the paper's sentence each one tests (with its section), what kind
of line each is, and the evaluation: every claim at a horizon, its verdict at 0.75x and
1.25x that time beside it, and the verdict under the previous fixed bands."""
from __future__ import annotations

import math

from ..horizon import DEFAULT_PEAK_RULE, Horizon, horizons
from ..study import Missing, NotApplicable, Study
from .core import FRAGILITY, Claim, Evaluation, Verdict, run_end
from .fabric import c6
from .material import c1
from .series import c7, c8, c9, c10, c11, c12, c13
from .stages import c2, c14
from .stress import anchor_horizon, c3, c4, c5, c5_height
from .uncertainty import Discretisation

__all__ = ["SECTIONS", "QUOTES", "CITATIONS", "CLAIMS", "TIMELESS", "KIND", "judge", "evaluate_at", "evaluate",
           "counted"]

# The paper's sections cited below, by number and title (checked against the paper's text).
SECTIONS = {
    "2.2.3": "Development of the Coupled Model",
    "2.2.4": "Validation of the CFD-DEM Coupled Model",
    "3.1": "Experimental Leakage-Erosion Process",
    "3.2.1": "Vertical Stress Analysis",
    "3.2.2": "Particle Contact Analysis",
    "3.3.1": "Effect of Defect Size",
    "3.3.2": "Effect of Groundwater Level",
}

# Each claim's sentences, verbatim (" ... " joins passages of the same section), the section
# and the figure.
CITATIONS = {
    "C1": ("Micro-parameters—particle friction coefficient, normal–tangential stiffness ratio, and rolling "
           "resistance coefficient—were iteratively tuned (trial-and-error) until the simulated macroscopic "
           "response matched that of the tested sand. ... fitting the Mohr–Coulomb strength envelope gives a "
           "simulated friction angle of 30.65°, within ±2° of the measured 28.9°.", "2.2.3", "Figure 5"),
    "C2": ("The upper boundary of this zone has not yet reached the ground surface, so the surface soil remains "
           "essentially stable, and no observable macroscopic settlement occurs. ... Once its upper boundary "
           "extends to the ground surface, the surface soil begins to move downward slowly, and the system enters "
           "a slow-settlement stage (Figure 7b–d). This stage occupies the longest portion of the evolution. ... "
           "the final collapse pit exhibits an inverted-cone profile in front view in both cases.", "2.2.4",
           "Figure 7"),
    "C3": ("in the initial stage before leakage (Figure 9a), the vertical stress increases with depth and is "
           "essentially uniform at a given elevation above the pipe.", "3.2.1", "Figure 9a"),
    "C4": ("Once leakage starts and the system enters a stress-redistribution stage (Figure 9b,c), a concave, "
           "symmetric, vertical stress pattern develops above the pipe: the stress directly above the defect drops "
           "markedly, whereas it increases on both sides and decays laterally.", "3.2.1", "Figure 9b,c"),
    "C5": ("in the later stage of erosion (Figure 9d), as the time steps advance, the peak side surge decreases "
           "from about 77 to 69 kPa and its vertical position shifts downward (toward smaller z), from z 2.5 m to "
           "z 2.0 m.", "3.2.1", "Figure 9d"),
    "C5z": ("in the later stage of erosion (Figure 9d), as the time steps advance, the peak side surge decreases "
            "from about 77 to 69 kPa and its vertical position shifts downward (toward smaller z), from z 2.5 m to "
            "z 2.0 m.", "3.2.1", "Figure 9d"),
    "C6": ("Once leakage starts, contact counts decrease in all directions due to particle loss and loosening of "
           "the skeleton; however, the horizontal sector exhibits the largest reduction, revealing pronounced "
           "anisotropy.", "3.2.2", "Figure 10"),
    "C7": ("The ground-surface settlement profiles extracted at 3 × 10^6 steps (Figure 13) show that the maximum "
           "settlement grows with defect size; for example, the 17 cm case is about 32% higher than the 13 cm "
           "case.", "3.3.1", "Figure 13"),
    "C8": ("As the defect size increases, the peak occurs earlier in time and the vertical displacement rate "
           "increases.", "3.3.1", "Figure 12"),
    "C9": ("the domain-wide peak vertical stress attained during the surge varies little among defect sizes. ... "
           "moreover, the final peak vertical stress decreases as defect size increases.", "3.3.1", "Figure 14"),
    "C10": ("both R H and R V decrease monotonically with increasing defect width; Δ H V peaks at 15 cm and "
            "slightly declines at 17 cm.", "3.3.1", "Figure 15"),
    "C11": ("at 3 × 10^6 steps the maximum surface settlement at GWL = 4 m exceeds those at 0 m and 3 m by 54.2% "
            "and 16.8%, respectively.", "3.3.2", "Figure 16"),
    "C12": ("The surge and subsequent drop are most pronounced at GWL = 4 m, with the peak decreasing from 76 kPa "
            "to 66 kPa; they are intermediate at GWL = 3 m (from 67 kPa to 60 kPa) and smallest at GWL = 0 m (from "
            "64 kPa to 60 kPa).", "3.3.2", "Figure 17"),
    "C13": ("meanwhile, Δ H V increases monotonically ... Relative to GWL = 0 m, at GWL = 4 m R V and R H decrease "
            "by approximately 6.4% and 11.0%, respectively, while Δ H V increases by about 38.2%.", "3.3.2",
            "Figure 18"),
    "C14": ("Ultimately, the collapse pit assumes an inverted cone shape, and the pit sidewall forms an angle with "
            "the horizontal that is approximately equal to the sand's internal friction angle", "3.1",
            "Figure 8f; the laboratory test"),
    "H": ("The surge and subsequent drop are most pronounced at GWL = 4 m, with the peak decreasing from 76 kPa to "
          "66 kPa", "3.3.2", "Figure 17"),
}
QUOTES = {cid: f"\"{text}\" (Sec. {sec} {SECTIONS[sec]}; {fig})" for cid, (text, sec, fig) in CITATIONS.items()}

# The kind of each line (core.KINDS): C1 is the calibration's target and H the horizon's
# own number (anchors); C3 holds for any bed settled under gravity (a sanity check).
KIND = {"C1": "anchor", "H": "anchor", "C3": "sanity"}
TIMELESS = {"C1", "C3"}  # read on the shear tests and the bed, before any leakage

CLAIMS = [
    (c1, Claim("C1", "simulated direct-shear friction angle", "30.65 deg (lab 28.9 deg)",
               "anchor (the calibration's target, stated and not counted): the Mohr-Coulomb peak angle of the "
               "calibrated micro-parameters (calibration.h5; Table 2's own when contact.source is table2) within the "
               "calibration tolerance (calibration.tol_deg, default 1 deg) of 30.65 deg, and |phi - 28.9 deg| <= 2 "
               "deg (the paper's own acceptance); Table 2's own angle (shear.h5) is stated beside it")),
    (c2, Claim("C2", "three stages (initial erosion without surface settlement, slow settlement, collapse); "
                     "final pit an inverted cone", "qualitative",
               "baseline up to the horizon: onset (first grain eroded) < slow settlement (max settlement reaches "
               "leakage.settlement_threshold_diameters mean diameters) < collapse (break of the best two-segment "
               "line fit of the settlement from slow settlement to the horizon) < horizon; settlement at onset below "
               "the threshold; the slow stage the longest of the three spans (the paper's 'longest portion') and "
               "the collapse line steeper than the slow one; both pit flanks at the horizon at 10-60 deg (a cone, "
               "neither a flat trough nor a shaft) with the bottom within half the pit width of the axis")),
    (c3, Claim("C3", "before leakage, vertical stress grows with depth and is uniform at a given elevation",
               "qualitative",
               "sanity check (stated, not counted: any bed settled under gravity has it): bed stress map, cell rows "
               "above the crown (without the top row and the wall columns): Spearman rank correlation of row-mean "
               "sigma_zz with depth >= 0.9 and median within-row coefficient of variation <= 0.3")),
    (c4, Claim("C4", "after onset, vertical stress low above the defect and high at the two shoulders",
               "qualitative",
               "baseline at 1/3 and 2/3 of the horizon (Figure 9 b,c, the stress-redistribution stage), circles "
               "averaged over the 1 s window, on each packing: the circle above the opening at the shoulders' mean "
               "height (or the lowest valid one above it) < 0.5 x the mean of the two shoulders (our reading of "
               "'drops markedly'), with soil above the opening at that height, one shoulder on each side and each "
               "above its own circle's stress in the bed before leakage (sample 0: 'increases on both sides'); "
               "reproduced when the 90 % Clopper-Pearson interval of the fraction of packings holding it lies above "
               "1/2, not reproduced when below. Shoulders: the largest valid circle (radius 0.2 pipe diameters, fine "
               "stress map) each side of the defect's vertical, 0.25-2.5 pipe diameters from it, from the crown to "
               "one radius below the surface")),
    (c5, Claim("C5", "baseline shoulder peak falls: its magnitudes", "77 -> 69 kPa",
               "the higher shoulder (as C4), the larger of its values at 1/3 and 2/3 of the horizon (Figure 9 b,c) "
               "and its value at the horizon (Figure 9d): 77 and 69 kPa each inside our 90 % prediction interval of "
               "one realisation over the packings (the paper ran one), widened by the discretisation error of "
               "shoulder_szz where measured, and the peak falling on a majority of packings (Clopper-Pearson)")),
    (c5_height, Claim("C5z", "baseline shoulder peak moves down: its heights", "z 2.5 -> 2.0 m",
                      "the same readings' heights: the paper's z 2.5 and 2.0 m of its 4 m box (1.5 and 2.0 m below "
                      "the surface, placed on this run's geometry: 0.5 D above the crown and onto it with the axis "
                      "2.5 m deep) each inside our 90 % prediction interval widened by the paper's reading "
                      "resolution (+-0.25 m, a 0.5 m grid), and the peak moving down on a majority of packings")),
    (c6, Claim("C6", "contacts fall in every direction; most in the horizontal sector", "R_H < R_V",
               "baseline at the horizon, contacts of the whole soil domain (also shown: the Figure 11 window, x "
               "1.5-6.5 m, z 0.5-3.5 m): no 5-deg bin gains contacts beyond its own replicates' range (R = N/N0 - 1 "
               "> range of that bin's R over the flowing replicates), and R_V - R_H > its replicates' range (sector "
               "means over +-15 deg about 0/180 and 90/270 deg, normalised by the onset counts); not measurable "
               "when R_V - R_H lies within that range of 0")),
    (c7, Claim("C7", "max surface settlement grows with W: 17 cm vs 13 cm", "+32 %",
               "the paired change S_max(largest W) / S_max(smallest W) - 1 at the horizon, packing by packing: "
               "reproduced when +32 % (the paper's one realisation) lies inside our 90 % prediction interval of one "
               "paired change and our 90 % confidence interval of the mean change excludes 0 with the paper's sign; "
               "not reproduced when +32 % lies outside the prediction interval, the CI excludes 0 with the other "
               "sign, or the CI holds 0 and excludes +32 % (no effect); otherwise not measurable, with the packings "
               "that would decide it. The change's own discretisation error where the ladder measured it")),
    (c8, Claim("C8", "larger W: peak vertical displacement earlier and faster", "qualitative",
               "up to the horizon: time at which the peak vertical displacement first reaches half the smallest "
               "case's maximum strictly decreasing with W, and the maximum rate of the 1 s moving average strictly "
               "increasing with W; not measurable when the time difference of the extreme openings is within the "
               "baseline replicates' spread of that time")),
    (c9, Claim("C9", "peak vertical stress surge similar for all W; final peak lower for larger W", "qualitative",
               "the paper's peak (above the pipe, horizon.PEAK_RULES; 1 s moving average): every opening's surge "
               "(maximum up to the horizon) within the baseline's surge +- the baseline replicates' relative range "
               "of it ('varies little': no larger than our noise), and the value at the horizon strictly decreasing "
               "with W; not measurable when that decrease is within the baseline replicates' spread")),
    (c10, Claim("C10", "R_H and R_V fall monotonically with W; Delta_HV = R_V - R_H peaks at 15 cm",
                "peak at 15 cm",
                "whole-domain fabric at the horizon: R_H and R_V strictly decreasing with W and Delta_HV largest at "
                "the opening nearest 15 cm, an interior opening of the series; not measurable when that peak's "
                "margin is within the baseline replicates' spread of Delta_HV (steps within the replicates' range "
                "of R_H, R_V are listed)")),
    (c11, Claim("C11", "max settlement at GWL 4 m vs 0 m and vs 3 m", "+54.2 %, +16.8 %",
                "at the horizon: +54.2 % within S_max(highest GWL) / S_max(GWL 0) - 1 +- u and +16.8 % within "
                "S_max(highest) / S_max(middle GWL) - 1 +- u, both positive; u as in C7; not measurable when a u is "
                "unmeasured or a band holds 0")),
    (c12, Claim("C12", "peak vertical stress surges then declines, more at higher GWL",
                "GWL 3: 67->60, GWL 0: 64->60 kPa (GWL 4: 76->66, the horizon's anchor)",
                "the paper's peak (above the pipe; 1 s moving average), each GWL: value at the horizon < surge "
                "(maximum up to it); surge and fall both strictly larger for higher GWL; the paper's GWL 3 and 0 m "
                "surges and later values within ours +- u (u = value x sqrt(s^2 + d^2), s the baseline replicates' "
                "relative range of the surge or the later value, d the discretisation error of peak_szz); the GWL "
                "4 m fall fixes the calibrated horizon and is its anchor line, not judged here; not measurable when "
                "the fall difference between GWL 3 and 0 m is within the baseline replicates' spread of the fall")),
    (c13, Claim("C13", "GWL 4 vs 0: contact retention falls, anisotropy grows; Delta_HV rising with GWL",
                "R_V -6.4 %, R_H -11.0 %, Delta_HV +38.2 %",
                "whole-domain fabric at the horizon, highest GWL vs GWL 0: -6.4 %, -11.0 % and +38.2 % within the "
                "changes of R_V, R_H and Delta_HV +- u (as C7, s of R_V, R_H, Delta_HV), each of the paper's sign, "
                "and Delta_HV strictly increasing with GWL; not measurable when a u is unmeasured or a band holds 0")),
    (c14, Claim("C14", "pit side-wall angle to the horizontal close to the internal friction angle", "~28.9 deg",
                "baseline pit once it has stopped widening (from some time to the run's end, at least 2 s, the 1 s "
                "moving average of its mean flank angle within 2 deg and its width within two surface bins) with its "
                "edge at least one pipe diameter from each side wall: the model's own friction angle (the calibrated "
                "material's, else the direct-shear fit's) within its mean flank angle +- u, u from the flowing "
                "replicates' finished angles (range) and half the left-right difference; otherwise not measurable, "
                "with the reason. Read on the finished pit, it does not depend on the reading time")),
    (anchor_horizon, Claim("H", "the calibrated horizon's own number: the baseline's peak falls 13.2 % below its surge",
                           "GWL 4: 76 -> 66 kPa",
                           "anchor (stated, not counted): the baseline's peak (the evaluation's rule) has fallen 13.2 % "
                           "below its surge at the calibrated horizon by construction; its surge is stated beside the "
                           "paper's 76 kPa (within the surge +- the replicates' range, with the discretisation error of "
                           "peak_szz where measured)")),
]
for _, _c in CLAIMS:
    _c.kind = KIND.get(_c.id, "prediction")


def counted(claims) -> list[Claim]:
    """The predictions among ``claims``: the lines the headline counts; a reading taken past
    the opening's orifice bound (no porous-flow law holds there) is not counted."""
    return [c for c in claims if c.kind == "prediction" and not c.darcy.startswith("past")]


def _verdict(res: Verdict, legacy: bool = False) -> tuple[str, str]:
    """``(verdict, note)`` of a criterion's answer, under the bands of now or the previous ones."""
    if res.judgement is not None and not legacy:
        j = res.judgement
        note = f" -- {j.verdict}: {j.reason}" if j.verdict == "not measurable" else ""
        return j.verdict, note
    if res.effect is not None and res.spread is not None and abs(res.effect) <= res.spread:
        return "not measurable", (f" -- not measurable: the effect ({100 * abs(res.effect):.1f} %) is within the "
                                  f"baseline replicates' spread ({100 * res.spread:.1f} %)")
    if legacy:
        ok = res.ok if res.legacy is None else res.legacy
        return ("reproduced" if ok else "not reproduced"), ""
    if res.unmeasurable:
        return "not measurable", f" -- not measurable: {res.unmeasurable}"
    return ("reproduced" if res.ok else "not reproduced"), ""


def judge(fn, template: Claim, study: Study, ev: Evaluation | None) -> Claim:
    """One claim read at the evaluation ``ev`` (None for a timeless one)."""
    c = template.blank()
    c.quote = QUOTES.get(c.id, "")
    if ev is not None:
        c.horizon, c.t_s = ev.horizon.name, ev.t
    try:
        res = fn(study) if template.id in TIMELESS else fn(ev)
        if not isinstance(res, Verdict):
            res = Verdict(*res)
        c.ours, c.value, c.u, c.paper, c.uncertainty = res.ours, res.value, res.u, res.paper, res.uncertainty
        c.verdict, note = _verdict(res)
        c.ours += note
        c.verdict_old = _verdict(res, legacy=True)[0]
        for key, text in (res.stats or {}).items():
            setattr(c, key, text)
        j = res.judgement
        if j is not None and j.verdict == "not measurable":
            if j.packings_to_decide is not None:
                c.packings_to_decide = str(j.packings_to_decide)
            elif "more than" in j.reason:
                c.packings_to_decide = "more than 200"
            elif "needs 2" in j.reason:
                c.packings_to_decide = "unknown: no spread yet (n < 2)"
            else:
                c.packings_to_decide = "no number would decide (the reason is in ours)"
        if ev is not None and template.id not in TIMELESS:
            if ev._darcy is None:  # one reading time, one state: not once per claim
                ev._darcy = darcy_state(study, ev)
            c.darcy = ev._darcy
    except NotApplicable as exc:
        c.ours, c.verdict = f"not applicable: {exc}", "not applicable"
        c.verdict_old = c.verdict
    except Missing as exc:
        c.ours, c.verdict = f"not measurable: {exc}", "not measurable"
        c.verdict_old = c.verdict
    return c


# Above this ratio of inflow to the opening's free-orifice bound no porous-flow law
# describes the water: a reading taken there is marked and not counted.
ORIFICE_BOUND = 1.0


def darcy_state(study: Study, ev: Evaluation) -> str:
    """"past the orifice bound" when any wet case's inflow at the reading time exceeds what
    its opening could pass as a free orifice (series orifice_ratio, recorded since the
    flow-regime series exist); "" otherwise or where it was not recorded."""
    worst = math.nan
    for run in study.crown_runs():
        if not run.water or not run.has("series/orifice_ratio"):
            continue
        t = min(ev.t, run_end(run))
        v = run.at("orifice_ratio", t)
        if math.isfinite(v):
            worst = v if not math.isfinite(worst) else max(worst, v)
    if not math.isfinite(worst):
        return ""
    return f"past the orifice bound ({worst:.2f}x)" if worst > ORIFICE_BOUND else f"within ({worst:.2f}x the bound)"


def _crown_end(study: Study) -> float:
    try:
        return min(run_end(r) for r in study.crown_runs())
    except (Missing, ValueError):
        return math.nan


def evaluate_at(study: Study, horizon: Horizon, disc: Discretisation | None = None,
                peak_rule: str | None = None, fragility: bool = True) -> list[Claim]:
    """All claims at one horizon, in order, each with its verdicts at FRAGILITY x the
    horizon's time (unless ``fragility`` is False) and whether it flips there."""
    ev = Evaluation(study, horizon, disc or Discretisation(), peak_rule or horizon.peak_rule or DEFAULT_PEAK_RULE)
    out = [judge(fn, template, study, ev) for fn, template in CLAIMS]
    if not fragility:
        return out
    end = _crown_end(study)
    probes = {}
    for f in FRAGILITY:
        t = f * horizon.t
        if math.isfinite(end) and t > end * (1 + 1e-9):
            probes[f] = None
        else:
            e = ev.at(t)
            probes[f] = [judge(fn, template, study, e) for fn, template in CLAIMS]
    for k, c in enumerate(out):
        seen = []
        for f, attr in zip(FRAGILITY, ("verdict_lo", "verdict_hi")):
            if probes[f] is None:
                setattr(c, attr, f"past the run's end ({end:.3g} s)")
            else:
                v = probes[f][k].verdict
                setattr(c, attr, v)
                seen.append(v)
        if c.verdict in ("not applicable",):
            c.fragile = ""
        elif any(v != c.verdict for v in seen):
            c.fragile = "fragile"
        elif len(seen) < len(FRAGILITY):
            c.fragile = "unknown: 1.25x is past the run's end" if seen else "unknown"
        else:
            c.fragile = "no"
    return out


def evaluate(study: Study, horizon: Horizon | None = None, disc: Discretisation | None = None,
             peak_rule: str = DEFAULT_PEAK_RULE, fragility: bool = True) -> list[Claim]:
    """All claims at ``horizon``, by default at every horizon that can be fixed (calibrated
    on the peak of ``peak_rule`` first, then paper-steps); with none, the time-dependent
    claims are not measurable and say why."""
    if horizon is not None:
        return evaluate_at(study, horizon, disc, peak_rule, fragility)
    verdict = "not measurable"
    try:
        hs = horizons(study, peak_rule)
        why = "no horizon could be fixed"
    except Missing as exc:
        hs, why = [], str(exc)
        if isinstance(exc, NotApplicable):  # e.g. no case of the paper's crown scene
            verdict = "not applicable"
    if not hs:
        out = []
        for fn, template in CLAIMS:
            if template.id in TIMELESS:
                out.append(judge(fn, template, study, None))
            else:
                c = template.blank()
                c.quote = QUOTES.get(c.id, "")
                c.ours, c.verdict, c.verdict_old = f"{verdict}: {why}", verdict, verdict
                out.append(c)
        return out
    return [c for h in hs for c in evaluate_at(study, h, disc, peak_rule, fragility)]
