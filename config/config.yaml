# Default reproduction: the paper's six cases (Table 3) on the paper's geometry, with
# disks 5x the paper's size so that `snakemake -j2` finishes on two cores in about an
# hour. Keys not given take the schema defaults (workflow/schemas/config.schema.yaml),
# which equal the package defaults. SI units.
profile: default
description: >-
  Paper geometry and cases (Table 3) at particle_scale 5; openings scaled with the
  particles so each keeps the paper's opening-to-diameter ratio.

particles:
  particle_scale: 5.0   # radii 30-45 mm instead of 6-9 mm: the finest that finishes in 60 min here

bed:
  stress_cell: 0.4      # m: about 5 mean diameters, so each cell averages ~30 disks

leakage:
  stress_cell: 0.4      # m, Love-Weber cells for the stress maps and peaks
  paper_steps: 3.0e+6   # the paper's 3e6 PFC steps, mapped to seconds by the paper-style timestep
  # The opening grows with the disks, so each keeps the paper's W/d ratio
  # (13, 15, 17 cm over the 15 mm mean diameter: 8.7, 10, 11.3).
  scale_opening_with_particles: true
  replicates: 1

shear:
  normal_stresses: [50000.0, 100000.0, 150000.0, 200000.0]   # Pa

# Paper Table 3: opening width at the paper's scale (m), groundwater level above the
# model bottom (m; 0 = no water). Case 6 repeats case 2 and shares its artefact.
cases:
  "1": {defect_width: 0.13, gwl: 4.0}
  "2": {defect_width: 0.15, gwl: 4.0}
  "3": {defect_width: 0.17, gwl: 4.0}
  "4": {defect_width: 0.15, gwl: 0.0}
  "5": {defect_width: 0.15, gwl: 3.0}
  "6": {defect_width: 0.15, gwl: 4.0}
