"""The paper's figures (4-18, less the experiment's Figure 8) from the artefacts, and
Figures V1-V4 of the scene variations beyond the paper (cases by defect position, layered
ground), drawn whenever a study holds them.

Every figure is a PNG with axes in SI units (stresses in kPa), a legend or colour bar,
and, on time axes, a second axis in the paper's PFC steps (t / paper_dt, the mapping the
case artefacts record). A figure whose inputs are absent is still written, as a panel
that names what is missing, so the workflow's outputs exist and the report says why.

``make_figures(study, out_dir)`` writes them all; each ``fig_*`` function draws one. They
live by section of the paper's results: ``model_shear`` (Figures 4-5), ``flow`` (6-7),
``baseline`` (9-11), ``by_width`` (12-15), ``by_gwl`` (16-18) and ``variations`` (V1-V4),
on the names, style, writer and decorations of ``common``; every name is importable from
here.
"""
from __future__ import annotations

import logging
from pathlib import Path

from ..study import Missing, Run, Study
from .baseline import fig_contact_rose, fig_force_chains, fig_stress_maps
from .by_gwl import fig_fabric_by_GWL, fig_peak_stress_by_GWL, fig_pits_by_GWL
from .by_width import fig_fabric_by_W, fig_peak_displacement_by_W, fig_peak_stress_by_W, fig_settlement_by_W
from .common import (DPI, FIGURES, STYLE, TITLES, _box_axes, _eval_time, _fabric_bars, _four, _grid,
                     _mark_horizon, _need, _plt, _save, _snap_title, _styled, _time_series, _wrap_titles, disks,
                     draw_pipe, gwl_label, horizon_time, paper_step_axis, placeholder, w_label)
from .flow import _water_run, fig_displacement_maps, fig_flow_field
from .model_shear import fig_model, fig_shear
from .variations import (LAYER_COLOURS, _common_time, _interfaces, _layer_legend, _mouths, _openings_short,
                         _water_title, defect_label, fig_eroded_by_layer, fig_erosion_by_defect, fig_layers_map,
                         fig_settlement_by_defect)

__all__ = ["DPI", "DRAW", "FIGURES", "LAYER_COLOURS", "STYLE", "TITLES", "Missing", "Run", "Study", "defect_label",
           "disks", "draw_pipe", "fig_contact_rose", "fig_displacement_maps", "fig_eroded_by_layer",
           "fig_erosion_by_defect", "fig_fabric_by_GWL", "fig_fabric_by_W", "fig_flow_field", "fig_force_chains",
           "fig_layers_map", "fig_model", "fig_peak_displacement_by_W", "fig_peak_stress_by_GWL",
           "fig_peak_stress_by_W", "fig_pits_by_GWL", "fig_settlement_by_W", "fig_settlement_by_defect",
           "fig_shear", "fig_stress_maps", "gwl_label", "horizon_time", "make_figures", "paper_step_axis",
           "placeholder", "w_label"]

log = logging.getLogger(__name__)


DRAW = {
    "fig04_model": fig_model,
    "fig05_shear": fig_shear,
    "fig06_flow_field": fig_flow_field,
    "fig07_displacement_maps": fig_displacement_maps,
    "fig09_stress_maps": fig_stress_maps,
    "fig10_contact_rose": fig_contact_rose,
    "fig11_force_chains": fig_force_chains,
    "fig12_peak_displacement_by_W": fig_peak_displacement_by_W,
    "fig13_settlement_by_W": fig_settlement_by_W,
    "fig14_peak_stress_by_W": fig_peak_stress_by_W,
    "fig15_fabric_by_W": fig_fabric_by_W,
    "fig16_pits_by_GWL": fig_pits_by_GWL,
    "fig17_peak_stress_by_GWL": fig_peak_stress_by_GWL,
    "fig18_fabric_by_GWL": fig_fabric_by_GWL,
    "figV1_settlement_by_defect": fig_settlement_by_defect,
    "figV2_erosion_by_defect": fig_erosion_by_defect,
    "figV3_layers_map": fig_layers_map,
    "figV4_eroded_by_layer": fig_eroded_by_layer,
}
assert tuple(DRAW) == FIGURES
DRAW = {name: _styled(draw) for name, draw in DRAW.items()}


def make_figures(study: Study, out_dir, only=None) -> dict:
    """Write every figure to ``out_dir/<name>.png``; ``{name: None or why it is a placeholder}``
    (also written to ``out_dir/status.json`` when all are drawn, for the report)."""
    out_dir = Path(out_dir)
    status = {}
    for name in FIGURES:
        if only and name not in only:
            continue
        path = out_dir / f"{name}.png"
        try:
            DRAW[name](study, path)
            status[name] = None
        except Missing as exc:
            log.warning("%s: drawn as a placeholder: %s", name, exc)
            placeholder(path, TITLES[name], str(exc))
            status[name] = str(exc)
    if not only:
        import json
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "status.json").write_text(json.dumps(status, indent=1))
    return status
