# The paper's own resolution: 6-9 mm disks (particle_scale 1) for 3e6 PFC steps.
# Far beyond a two-core machine (about 150k disks per case); meant for a large node.
# A complete profile: config/config.yaml is not read with --configfile.
profile: paper
description: >-
  Paper geometry, particle size (particle_scale 1) and duration (3e6 PFC steps), the
  six cases of Table 3.

# The burial depth of 2.5 D read to the pipe's axis, as the default (config/config.yaml).
geometry:
  pipe_z: 1.5

particles:
  particle_scale: 1.0

leakage:
  fabric_region: [2.5, 5.5, 2.0, 4.0]   # m: from the crown to the surface, 1.5 D either side of the axis
  paper_steps: 3.0e+6
  scale_opening_with_particles: true   # a no-op at particle_scale 1: the paper's openings
  replicates: 1

# The paper's velocity inlet at the flux of each case's onset head solution, as the default.
seepage:
  top_boundary: onset_flux

shear:
  normal_stresses: [50000.0, 100000.0, 150000.0, 200000.0]   # Pa

cases:
  "1": {defect_width: 0.13, gwl: 4.0}
  "2": {defect_width: 0.15, gwl: 4.0}
  "3": {defect_width: 0.17, gwl: 4.0}
  "4": {defect_width: 0.15, gwl: 0.0}
  "5": {defect_width: 0.15, gwl: 3.0}
  "6": {defect_width: 0.15, gwl: 4.0}
