"""Measurements on DEM states: stress, fabric, surface, pit, displacement, stages.

All functions are pure and act on numpy arrays in SI units (2D plane strain,
forces per metre run, z up). See each module's docstring for the definitions
and sign conventions:

* :mod:`.stress`       Love-Weber stress on cells / in circles / per particle, peaks, shoulders
* :mod:`.fabric`       contact-normal histograms, retention R = N/N0, R_H, R_V
* :mod:`.surface`      surface profile, settlement, pit width and depth
* :mod:`.pit`          pit flank angles to the horizontal (claim C14)
* :mod:`.displacement` peak vertical displacement, displacement maps
* :mod:`.stages`       erosion / slow settlement / collapse times, lead time
* :mod:`.network`      coordination number, kinetic energy
"""

from .displacement import (DisplacementField, PeakDisplacement, displacement_grid,
                           peak_vertical_displacement)
from .fabric import (FabricChange, angle_histogram, contact_angles, fabric_change,
                     fabric_tensor, retention, sector_bins, sector_means)
from .network import KineticEnergy, contact_counts, coordination_number, kinetic_energy
from .pit import Flank, PitFlanks, fit_line_tls, flank_angles, pit_outline
from .stages import (LeadTime, Stages, SurgeSummary, collapse_time, detect_stages,
                     first_crossing, lead_time, onset_time, settlement_rate, surge_summary,
                     surge_time)
from .stress import (Grid, Peak, Shoulders, StressField, make_grid, particle_stress,
                     peak_stress, shoulder_peaks, stress_circles, stress_grid, wall_cell_mask)
from .surface import (PitMetrics, SurfaceProfile, pit_metrics, settlement_profile,
                      surface_profile)

__all__ = [
    "DisplacementField", "PeakDisplacement", "displacement_grid", "peak_vertical_displacement",
    "FabricChange", "angle_histogram", "contact_angles", "fabric_change", "fabric_tensor",
    "retention", "sector_bins", "sector_means",
    "KineticEnergy", "contact_counts", "coordination_number", "kinetic_energy",
    "Flank", "PitFlanks", "fit_line_tls", "flank_angles", "pit_outline",
    "LeadTime", "Stages", "SurgeSummary", "collapse_time", "detect_stages", "first_crossing",
    "lead_time", "onset_time", "settlement_rate", "surge_summary", "surge_time",
    "Grid", "Peak", "Shoulders", "StressField", "make_grid", "particle_stress", "peak_stress",
    "shoulder_peaks",
    "stress_circles", "stress_grid", "wall_cell_mask",
    "PitMetrics", "SurfaceProfile", "pit_metrics", "settlement_profile", "surface_profile",
]

from .porosity import porosity, porosity_profile, solid_raster  # noqa: E402

__all__ += ["porosity", "porosity_profile", "solid_raster"]
