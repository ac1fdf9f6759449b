# Example profile: the same opening at the crown and at the right shoulder (45 deg from
# the crown), water at the surface (docs/manual/defects.md). A complete
# profile (config/config.yaml is not read with --configfile), coarse and short: the
# paper's box and pipe at particle_scale 3, 4 s of leakage, one packing. Not a
# reproduction of the paper: its claims about the W and GWL series are not measurable.
profile: shoulder_defect
description: >-
  Paper geometry at particle_scale 3, the calibrated material of the default run given
  directly (contact.source table2), 4 s of leakage: a 17 cm opening (paper scale) at the
  crown and at the right shoulder, GWL 4 m.

particles:
  particle_scale: 3.0   # radii 18-27 mm, mean diameter 45 mm

bed:
  stress_cell: 0.4      # m

# The default profile's calibrated micro-parameters at scale 3, as its calibration gave them
# on 2026-12-15 (the current default's own calibration is named in the header of
# docs/runs/jam.md; how it is done: docs/manual/calibration.md), given directly so this
# profile runs no calibration.
contact:
  source: table2
  friction: 0.1865
  rolling_friction: 0.3
  stiffness_ratio: 2.0

shear:
  normal_stresses: [50000.0, 100000.0]   # Pa; two tests for claim C1 only

leakage:
  duration: 4.0         # s
  time_scaling: none
  stress_cell: 0.4      # m
  output_interval: 0.1  # s
  snapshots: 9
  scale_opening_with_particles: true    # 0.17 m x 3 = 0.51 m, 11.3 mean diameters
  replicates: 1

cases:
  crown: {defect_width: 0.17, gwl: 4.0}
  shoulder: {defect_width: 0.17, gwl: 4.0, defect_angle: 45.0}   # deg from the crown, towards +x
