# Smoke profile: a tiny box that runs the whole chain (shear, calibration, bed, three
# cases, figures, claims, report) in 1-2 minutes on two cores (docs/manual/workflow.md,
# "Profiles"). Not a reproduction: its claims verdicts mean nothing.
# A complete profile: config/config.yaml is not read with --configfile.
profile: smoke
description: >-
  Tiny 1.6 m x 0.8 m box, 2x disks, three short cases (one without water), two normal
  stresses in a small shear box; exercises every rule.

geometry:
  width: 1.6
  height: 0.8
  pipe_x: 0.8
  pipe_z: 0.3
  pipe_diameter: 0.4

particles:
  particle_scale: 2.0

bed:
  expansion_steps: 5000
  max_steps: 100000
  stress_cell: 0.1
  porosity_tolerance: 0.01

shear:
  normal_stresses: [50000.0, 100000.0]   # Pa
  length_diameters: 24.0
  height_diameters: 12.0
  max_displacement: 0.05
  consolidation_steps: 50000
  rate_check: false

# Two calibration trials at most, on the small box: exercises the rule, not a calibration.
calibration:
  max_trials: 2
  tol_deg: 2.0

leakage:
  duration: 1.5            # s; overrides paper_steps
  output_interval: 0.1
  checkpoint_interval: 0.5
  stress_cell: 0.1
  fabric_region: [0.3, 1.3, 0.3, 0.8]
  # The openings are given in model metres here (W/d of 8 and 10 at 2x disks).
  scale_opening_with_particles: false
  replicates: 1

cases:
  "1": {defect_width: 0.24, gwl: 0.8}
  "2": {defect_width: 0.30, gwl: 0.8}
  "4": {defect_width: 0.30, gwl: 0.0}
