"""The claims table: C1-C14 of the paper (README, "Claims") and the horizon's anchor H,
each measured on the artefacts.

Every "ours" value is computed here from the HDF5 artefacts; nothing is typed in. Each
claim states its criterion, the paper's sentence it tests (with its section), and where
its band comes from. Three kinds of line (core.KINDS): *predictions* are counted in the
headline ("k of n predictions reproduced"); *anchors* (C1, the calibration's target; H, the
number that fixes the calibrated horizon) and the *sanity check* (C3) are stated, never
counted. Verdicts: ``reproduced``, ``not reproduced``, ``not measurable`` (an input is
missing, the uncertainty could not be measured, or the effect is within it; the reason is
given in "ours") or ``not applicable``.

Claims are read at an evaluation **horizon** (:mod:`..horizon`): the *calibrated* one,
fixed by one published number of the baseline alone (its peak stress above the pipe 13.2 %
below its surge, the paper's 76 -> 66 kPa at GWL 4 m), and the *paper-steps* one. Each
verdict is also read at 0.75x and 1.25x the horizon's time and marked fragile when it
differs there. A value carries our own uncertainty (:mod:`.uncertainty`: the replicates'
spread and, where measured, the discretisation error); a claim reproduces when the paper's
value lies within it and the trend's sign holds.

One room per job: :mod:`.core` (records, the evaluation, quantities), :mod:`.uncertainty`,
the criteria by group (:mod:`.material` C1, :mod:`.stages` C2 and C14, :mod:`.stress` C3-C5
and H, :mod:`.fabric` C6, :mod:`.series` C7-C13), :mod:`.registry` (order, citations,
evaluation), :mod:`.tables` (csv and markdown), :mod:`.peak_location` and :mod:`.plot`.
"""
from .core import (COLUMNS, FRAGILITY, KINDS, LAB_PHI, MIN_REPLICATES, VERDICTS, Claim, Evaluation, Verdict,
                   flanks, peak_at, peak_surge, retention, settlement, smoothed, surge)
from .material import c1, layer_calibrations, model_phi
from .peak_location import write_peak_location, zone_of
from .plot import plot_against_horizon
from .registry import CITATIONS, CLAIMS, KIND, QUOTES, SECTIONS, TIMELESS, counted, evaluate, evaluate_at, judge
from .tables import (defect_table, headline, jam_table, markdown_table, md_cell, state_table, write_csv,
                     write_markdown)
from .uncertainty import Band, Discretisation

# Names kept from the single-module layout.
_md_cell = md_cell
_layer_calibrations = layer_calibrations
_judge = judge

__all__ = ["Claim", "Verdict", "Evaluation", "evaluate", "evaluate_at", "state_table", "write_csv",
           "write_markdown", "jam_table", "defect_table", "COLUMNS", "VERDICTS", "KINDS", "MIN_REPLICATES",
           "FRAGILITY", "LAB_PHI", "CLAIMS", "KIND", "QUOTES", "CITATIONS", "SECTIONS", "TIMELESS", "counted",
           "headline", "judge", "markdown_table", "md_cell", "plot_against_horizon", "write_peak_location",
           "zone_of", "Discretisation", "Band", "c1", "layer_calibrations", "model_phi", "flanks", "peak_at",
           "peak_surge", "retention", "settlement", "smoothed", "surge"]
