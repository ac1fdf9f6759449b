"""The paper's figures (4-18, without the experiment's 8) from the workflow's artefacts."""
from __future__ import annotations

FIGURES = ("fig04_model", "fig05_shear", "fig06_flow_field", "fig07_displacement_maps",
           "fig09_stress_maps", "fig10_contact_rose", "fig11_force_chains",
           "fig12_peak_displacement_by_W", "fig13_settlement_by_W", "fig14_peak_stress_by_W",
           "fig15_fabric_by_W", "fig16_pits_by_GWL", "fig17_peak_stress_by_GWL",
           "fig18_fabric_by_GWL")
