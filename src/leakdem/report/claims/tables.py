"""The claims as tables: claims.csv, claims.md (the headline counts predictions only), the
state of every case at a horizon, the cases with openings away from the crown, and the
openings that jammed."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ... import measure as ms
from ..horizon import DEFAULT_PEAK_RULE, PEAK_RULES, Horizon, horizons, horizons_by_rule
from ..study import Missing, Run, Study
from .core import COLUMNS, FRAGILITY, MIN_REPLICATES, VERDICTS, Evaluation, geometry, mean_diameter, \
    settlement_threshold
from .registry import CLAIMS, TIMELESS, counted, judge
from .uncertainty import Discretisation

__all__ = ["write_csv", "markdown_table", "write_markdown", "state_table", "defect_table", "jam_table",
           "headline", "md_cell", "OWN_GEOMETRY"]


def write_csv(claims, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for c in claims:
            w.writerow(c.row())
    return path


def md_cell(s):
    if isinstance(s, float):
        s = "" if not math.isfinite(s) else f"{s:.4g}"
    return str(s).replace("|", "\\|").replace("\n", " ")


MD_COLUMNS = ("id", "claim", "paper_value", "ours", "n", "ci90", "pi90", "pair_correlation", "verdict",
              "packings_to_decide", "verdict_lo", "verdict_hi", "fragile", "darcy")
MD_HEAD = {"verdict_lo": f"at {FRAGILITY[0]:g}x", "verdict_hi": f"at {FRAGILITY[1]:g}x", "paper_value": "paper",
           "ci90": "CI90 of our mean", "pi90": "PI90 of one realisation", "pair_correlation": "pairs' correlation",
           "packings_to_decide": "packings to decide", "darcy": "inflow vs orifice bound"}
SUMMARY_COLUMNS = ("id", "claim", "paper_value", "verdict", "n", "ci90", "pi90", "packings_to_decide")


def markdown_table(claims, columns=MD_COLUMNS) -> str:
    lines = ["| " + " | ".join(MD_HEAD.get(k, k) for k in columns) + " |", "|" + "---|" * len(columns)]
    for c in claims:
        lines.append("| " + " | ".join(md_cell(getattr(c, k)) for k in columns) + " |")
    return "\n".join(lines)


def headline(claims) -> str:
    """"k of n predictions reproduced, m not reproduced, j not measurable" with the fragile
    ones, the readings past the orifice bound (not counted), and the anchors and sanity
    checks stated apart."""
    pred = counted(claims)
    n_ok = sum(c.verdict == "reproduced" for c in pred)
    rest = ", ".join(f"{sum(c.verdict == v for c in pred)} {v}" for v in VERDICTS[1:] if v != "not applicable"
                     or any(c.verdict == v for c in pred))
    past = [c.id for c in claims if c.kind == "prediction" and c.darcy.startswith("past")]
    fragile = [c.id for c in pred if c.fragile == "fragile"]
    text = f"**{n_ok} of {len(pred)} predictions reproduced, {rest}**"
    if past:
        text += f" ({len(past)} read past the opening's orifice bound, not counted: {', '.join(past)})"
    text += " (x"
    text += (f"; fragile within {FRAGILITY[0]:g}-{FRAGILITY[1]:g}x the horizon: {', '.join(fragile)})." if fragile
             else "; none fragile).")
    text = text.replace(" (x; ", " (")
    for kind, label in (("anchor", "Anchors (stated, not counted)"), ("sanity", "Sanity check (stated, not counted)")):
        cs = [c for c in claims if c.kind == kind]
        if cs:
            text += f" {label}: " + ", ".join(f"{c.id} {c.verdict}" for c in cs) + "."
    return text


def _provenance_lines(study: Study | None) -> list[str]:
    """Date, revisions and machines: of this table and of the artefacts it reads."""
    import datetime
    import json
    import os
    from ...io import git_revision, host_cpu
    revs, cpus, digests = set(), set(), set()
    for r in (study.runs if study is not None else []):
        for x in study.replicates(r):
            revs.add(str(x.attrs.get("git_revision", "unknown"))[:7])
            digests.add(str(x.attrs.get("run_digest", "unknown")))
            try:
                cpus.add(json.loads(x.attrs.get("versions", "{}")).get("cpu", "unknown"))
            except (TypeError, json.JSONDecodeError):
                cpus.add("unknown")
    lines = [f"- date: {datetime.date.today().isoformat()}",
             f"- revision: {git_revision()[:7]} (this table)" + (f"; the artefacts computed at {', '.join(sorted(revs))} "
                                                             f"(run digest {', '.join(sorted(digests))})" if revs else ""),
             f"- machine: {os.cpu_count()} cores, {host_cpu()['cpu']} (this table)"
             + (f"; the artefacts on {', '.join(sorted(cpus))}" if cpus else ""), ""]
    return lines


def summary_table(claims) -> str:
    """The one-screen summary: id, claim, paper, verdict, n and the intervals."""
    return markdown_table(claims, SUMMARY_COLUMNS)


def _is_paper_scene(study: Study) -> bool:
    """The paper's box and pipe, its burial depth read to the axis (the default) or to the crown."""
    g = study.geometry()
    return (math.isclose(g["width"], 8.0) and math.isclose(g["height"], 4.0)
            and math.isclose(g["pipe_diameter"], 1.0)
            and any(math.isclose(g["pipe_z"], z) for z in (1.0, 1.5)))


def state_table(study: Study, horizon: Horizon) -> list[dict]:
    """Per case at the horizon: max settlement, pit width, eroded mass, whether the pit
    reaches a side wall (the outermost surface bins settled beyond the threshold) and
    whether any surface bin has drained to the pipe crown."""
    g, crown = geometry(study)
    rows = []
    for r in study.crown_runs():  # the others have a table of their own (defect_table)
        t = min(horizon.t, float(r.series("t")[-1]))
        x, h, h0 = r.surface_at(t)
        thr = settlement_threshold(r)
        s = h0 - h
        rows.append({"case": " = ".join(r.names), "W_cm": 100 * r.W, "gwl_m": r.gwl, "t_s": t,
                     "max_settlement_m": r.at("max_settlement", t), "pit_width_m": r.at("pit_width", t),
                     "eroded_kg_per_m": r.at("removed_mass", t),
                     "pit_at_wall": bool(np.nan_to_num(s[0]) > thr or np.nan_to_num(s[-1]) > thr),
                     "drained_to_crown": bool(np.nanmin(h) <= crown + mean_diameter(r))})
    return rows


# The claims that read one case on its own geometry; the others compare Table 3's crown
# cases (C5: the paper's crown-baseline numbers; C7-C13: the W and GWL series).
OWN_GEOMETRY = ("C2", "C4", "C6", "C14")


class _OneRun(Study):
    """A study whose baseline is one given run (a case with openings away from the crown),
    so the single-case claims read it on its own geometry."""

    def __init__(self, study: Study, run: Run):
        self.__dict__.update(study.__dict__)
        self._run = run

    def baseline(self) -> Run:
        return self._run


def defect_table(study: Study, horizon: Horizon) -> list[dict]:
    """Per case with an opening away from the crown (or several), at the horizon (or its
    end, if sooner): its openings, eroded mass, max settlement and where, the pit's
    centre, width and offsets from the pipe axis and the defect's vertical, and every
    claim read on its own geometry or "not applicable" with the reason."""
    g = study.geometry()
    rows = []
    for r in study.defect_runs():
        t = min(horizon.t, float(r.series("t")[-1]))
        x, h, h0 = r.surface_at(t)
        s = np.nan_to_num(h0 - h, nan=0.0)
        thr = settlement_threshold(r)
        pit = ms.pit_metrics(x, s, threshold=thr)
        inside = np.flatnonzero(s > thr)
        centre = 0.5 * (x[inside[0]] + x[inside[-1]]) if inside.size else math.nan
        xa, _ = r.axis(g)
        ev = Evaluation(_OneRun(study, r), Horizon(horizon.name, t, horizon.rule))
        claims = {}
        for fn, template in CLAIMS:
            if template.id in TIMELESS or template.id == "H":
                continue
            if template.id in OWN_GEOMETRY:
                claims[template.id] = judge(fn, template, ev.study, ev)
            else:
                c = template.blank()
                c.verdict = "not applicable"
                c.ours = ("not applicable: it compares the paper's cases of Table 3, each with one opening at the "
                          "crown" + (", with the paper's crown-baseline stresses" if template.id == "C5" else
                                     ", along the W or GWL series") + "; this case's openings are at "
                          + ", ".join(f"{a:g}" for _, a in r.defects) + " deg")
                claims[template.id] = c
        rows.append({"case": " = ".join(r.names), "openings": r.defects, "gwl_m": r.gwl, "t_s": t,
                     "eroded_kg_per_m": r.at("removed_mass", t), "max_settlement_m": r.at("max_settlement", t),
                     "max_settlement_x_m": r.at("max_settlement_x", t), "pit_width_m": float(pit.width),
                     "pit_centre_x_m": float(centre), "pit_offset_pipe_m": float(centre - g["pipe_x"]),
                     "pit_offset_defect_m": float(centre - xa), "defect_axis_x_m": float(xa),
                     "claims": claims})
    return rows


def jam_table(study: Study) -> list[dict]:
    """Per case: realisations run, how many jammed at once (Run.opening_jammed) and their
    bed seeds. A jam is a result of the scene at that opening, reported with its count."""
    rows = []
    for r in study.runs:
        reps = study.replicates(r)
        jammed = [x for x in reps if x.opening_jammed()]
        rows.append({"case": " = ".join(r.names), "W_cm": 100 * r.W, "gwl_m": r.gwl, "realisations": len(reps),
                     "jammed": len(jammed), "seeds": [x.seed for x in reps],
                     "jammed_seeds": [x.seed for x in jammed]})
    return rows


def _horizon_lines(study: Study, rule: str, disc: Discretisation | None = None) -> list[str]:
    """Both calibrated horizons (the default peak and the previous one) and the paper-steps one."""
    out = ["## Horizons", ""]
    try:
        by = horizons_by_rule(study)
    except Missing as exc:
        return out + [f"No horizon: {exc}", ""]
    for r in sorted(by, key=lambda k: k != rule):
        h = by[r]
        lab = f"calibrated on the {PEAK_RULES[r]}" + (" (used below)" if r == rule else " (stated, not used)")
        if isinstance(h, Horizon):
            fin = [x for x in h.replicate_times if math.isfinite(x)]
            reps = (f" Replicate horizons: {', '.join(f'{x:.3g}' for x in h.replicate_times)} s (range "
                    f"{max(fin) - min(fin):.3g} s)." if len(h.replicate_times) > 1 and fin else "")
            d = (disc or Discretisation()).get("horizon")
            reps += (f" Discretisation error of the horizon: {100 * d:.1f} % ({d * h.t:.3g} s)." if d is not None
                     else " Discretisation error of the horizon: unmeasured.")
            out.append(f"- {lab}: **t = {h.t:.3g} s**. Fixed by: {h.rule}.{reps}")
        else:
            out.append(f"- {lab}: none ({h})")
    for h in horizons(study, rule):
        if h.name == "paper_steps":
            out.append(f"- paper steps: t = {h.t:.3g} s ({h.rule})")
    out += ["", "Where the peak lies in each definition, over time and by zone: `peak_location.md`.", ""]
    return out


UNCERTAINTY_NOTE = (
    "Uncertainty: every case runs on the same packings (bed seeds); a packing whose opening jammed at once is "
    "left out of that case and counted. A value is judged on its ensemble: the paper ran one realisation per "
    "case, so its value is asked to be a plausible single draw of our model, inside our 90 % prediction interval "
    "(Student t, mean +- t sd sqrt(1 + 1/n)), widened in quadrature by the discretisation error where the "
    "particle-size ladder measured it. A change between two cases is read packing by packing (r_k = a_k / b_k - "
    "1, pairs with a jammed member left out and counted); it is reproduced when the paper's change lies inside "
    "the prediction interval of one paired change and the 90 % confidence interval of our mean change excludes "
    "zero with the paper's sign; not reproduced when the paper's change lies outside that prediction interval, "
    "the interval establishes the opposite sign, or it holds zero while excluding the paper's change (no effect). "
    "A qualitative claim is read on every packing and judged on the fraction holding it (its 90 % Clopper-Pearson "
    "interval above or below 1/2). Otherwise the claim is not measurable, and the table says how many packings "
    "would decide it at the observed spread. A change's discretisation error is its own where the ladder ran the "
    "pair; it is never borrowed from the baseline's absolute error (a bias both cases share cancels in their "
    f"ratio). Each verdict is also read at {FRAGILITY[0]:g}x and {FRAGILITY[1]:g}x the horizon's time: one that "
    "differs there is marked fragile. A reading at which a wet case's inflow exceeds what its opening could pass as "
    "a free orifice (W sqrt(2 g dh)) is marked and not counted: no porous-flow law holds there.")


def write_markdown(claims, path, title="Claims C1-C14", study: Study | None = None, peak_rule: str = DEFAULT_PEAK_RULE,
                   disc: Discretisation | None = None):
    """claims.md: the horizons, a table per horizon (predictions, then anchors and the
    sanity check), the state of every case, the defect and jam tables, what changed between
    horizons and against the previous bands, and every criterion with the paper's sentence."""
    by_h: dict = {}
    for c in claims:
        by_h.setdefault(c.horizon, []).append(c)
    parts = [f"# {title}", ""] + _provenance_lines(study)
    if by_h:
        first_name, first_cs = next(iter(by_h.items()))
        t0 = first_cs[0].t_s
        parts += [f"## Summary (at the {first_name.replace('_', '-') or 'no'} horizon"
                  + (f", t = {t0:.3g} s" if math.isfinite(t0) else "") + ")", "", headline(first_cs), "",
                  summary_table(counted(first_cs)), ""]
    if study is not None and not _is_paper_scene(study):
        parts += ["> **This profile's scene is not the paper's** (8 x 4 m box, 1 m pipe centred 1 m above the "
                  "bottom): the paper's numbers do not apply to it, and the verdicts below only show that the chain "
                  "runs. They mean nothing about the paper's claims.", ""]
    parts += ["Every value under \"ours\" is measured on this profile's artefacts (leakdem.report.claims); the "
              "criteria, the paper's sentences and the bands' sources are listed at the end. Three kinds of line: "
              "*predictions* are counted; *anchors* (C1, the calibration's target; H, the number that fixes the "
              "calibrated horizon) and the *sanity check* (C3) are stated, never counted.", "",
              UNCERTAINTY_NOTE + " Discretisation: " + ("; ".join(f"{q} {100 * e:.1f} %" for q, e in disc.rel.items())
                                                        + f" ({disc.shown()})" if disc is not None and disc.rel
                                                        else "unmeasured (no --discretisation table)") + ".",
              ""]
    if disc is not None and disc.source:
        src = sorted(set(disc.source.values()))
        parts += [f"Discretisation tables used: `{disc.shown()}` ({'; '.join(src)}).", ""]
    hz = {}
    if study is not None:
        parts += _horizon_lines(study, peak_rule, disc)
        try:
            hz = {h.name: h for h in horizons(study, peak_rule)}
        except Missing:
            hz = {}
    for name, cs in by_h.items():
        t = cs[0].t_s
        head = f"## At the {name.replace('_', '-')} horizon" if name else "## Without a horizon"
        parts += [head + (f" (t = {t:.3g} s)" if math.isfinite(t) else ""), ""]
        if name in hz:
            h = hz[name]
            parts += [f"Fixed by: {h.rule}."
                      + (f" Replicate horizons: {', '.join(f'{x:.3g}' for x in h.replicate_times)} s."
                         if len(h.replicate_times) > 1 else ""), ""]
        parts += [headline(cs), "", "Predictions:", "", markdown_table(counted(cs)), "",
                  "Anchors and sanity check (stated, not counted):", "",
                  markdown_table([c for c in cs if c.kind != "prediction"],
                                 ("id", "kind", "claim", "paper_value", "ours", "uncertainty", "verdict")), ""]
        if study is not None and name in hz:
            rows = state_table(study, hz[name])
            parts += ["State of every case at this horizon:", "",
                      "| case | W (cm) | GWL (m) | max settlement (m) | pit width (m) | eroded (kg/m) | pit at a side wall | "
                      "surface drained to the crown |", "|---|---|---|---|---|---|---|---|"]
            parts += [f"| {r['case']} | {r['W_cm']:.0f} | {r['gwl_m']:g} | {r['max_settlement_m']:.3g} | "
                      f"{r['pit_width_m']:.3g} | {r['eroded_kg_per_m']:.4g} | {'yes' if r['pit_at_wall'] else 'no'} | "
                      f"{'yes' if r['drained_to_crown'] else 'no'} |" for r in rows]
            parts.append("")
    if study is not None and study.defect_runs() and hz:
        h = hz.get("calibrated") or next(iter(hz.values()))
        rows = defect_table(study, h)
        parts += [f"## Cases with openings away from the crown (at the {h.name.replace('_', '-')} horizon, "
                  f"t = {h.t:.3g} s, or their end)", "",
                  "These cases are not in the tables above: the paper's claims are about its crown cases. Angles "
                  "are from the crown, positive towards +x; the pit's centre is the middle of the surface bins "
                  "settled beyond the threshold; offsets are from the pipe axis and from the vertical through the "
                  "defect's mouth.", "",
                  "| case | openings (m, deg) | GWL (m) | t (s) | eroded (kg/m) | max settlement (m) at x (m) | "
                  "pit width (m) | pit centre x (m) | from the pipe axis (m) | from the defect's vertical (m) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        parts += [f"| {r['case']} | {'; '.join(f'{w:.3g} at {a:g}' for w, a in r['openings'])} | {r['gwl_m']:g} | "
                  f"{r['t_s']:.3g} | {r['eroded_kg_per_m']:.4g} | {r['max_settlement_m']:.3g} at "
                  f"{r['max_settlement_x_m']:.3g} | {r['pit_width_m']:.3g} | {r['pit_centre_x_m']:.3g} | "
                  f"{r['pit_offset_pipe_m']:+.3g} | {r['pit_offset_defect_m']:+.3g} |" for r in rows]
        parts += ["", "The claims on these cases: C2, C4, C6 and C14 read each case on its own geometry (the pit "
                  "about the defect's vertical, the stress above the defect's mouth); the others are not "
                  "applicable.", "", "| case | id | ours | verdict |", "|---|---|---|---|"]
        parts += [f"| {r['case']} | {cid} | {md_cell(c.ours)} | {c.verdict} |"
                  for r in rows for cid, c in r["claims"].items()]
        parts.append("")
    if study is not None and study.runs:
        parts += ["## Openings that jammed", "",
                  "A realisation jams when no grain leaves through the opening in the second half of the first "
                  "0.5 s (docs/manual/jamming.md). Jammed baseline replicates are kept out of the replicate spread "
                  "(they are the other outcome, not noise of the flowing one) and counted here.", "",
                  "| case | W (cm) | GWL (m) | realisations (bed seeds) | jammed | seeds jammed |", "|---|---|---|---|---|---|"]
        parts += [f"| {r['case']} | {r['W_cm']:.0f} | {r['gwl_m']:g} | {r['realisations']} "
                  f"({', '.join(map(str, r['seeds']))}) | {r['jammed']}/{r['realisations']} | "
                  f"{', '.join(map(str, r['jammed_seeds'])) or '-'} |" for r in jam_table(study)]
        parts.append("")
    if len(by_h) > 1:
        names = list(by_h)
        a, b = by_h[names[0]], by_h[names[1]]
        changed = [(x.id, x.verdict, y.verdict) for x, y in zip(a, b) if x.verdict != y.verdict]
        parts += [f"## Verdicts that differ between the {names[0]} and {names[1]} horizons", ""]
        parts += [f"- {i}: {va} at the {names[0]} horizon, {vb} at the {names[1]}" for i, va, vb in changed] or ["- none"]
        parts.append("")
    first = next(iter(by_h.values())) if by_h else []
    parts += ["## Criteria", "", "| id | kind | criterion | the paper |", "|---|---|---|---|"]
    parts += [f"| {c.id} | {c.kind} | {md_cell(c.criterion)} | {md_cell(c.quote)} |" for c in first]
    parts += [""]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts))
    return path
