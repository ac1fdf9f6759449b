# Verdicts that do not depend on the draw: the default profile on bed seeds 6-10, disjoint from the
# default's 1-5, every case to 3.3 s (past 1.25 x the default's
# calibrated horizons, 1.7-2.1 s); its claims beside the default's (`leakdem claims` on results/disjoint_seeds) show which verdicts follow the packings.
profile: disjoint_seeds
description: 'The default on the next five bed seeds (6-10), every case to 3.3 s:
  a second, disjoint ensemble.'
geometry:
  pipe_z: 1.5
particles:
  particle_scale: 3.0
bed:
  stress_cell: 0.4
  seed: 6
leakage:
  stress_cell: 0.4
  fabric_region:
  - 2.5
  - 5.5
  - 2.0
  - 4.0
  paper_steps: 825000.0
  output_interval: 0.1
  snapshots: 13
  scale_opening_with_particles: true
  time_scaling: beverloo
  replicates: 5
  replicate_duration: 4.5
shear:
  normal_stresses:
  - 50000.0
  - 100000.0
  - 150000.0
  - 200000.0
seepage:
  porosity_method: kernel
  kernel_diameters: 8.0
  top_boundary: onset_flux
contact:
  source: calibrated
calibration:
  target_deg: 30.65
  tol_deg: 1.0
  knobs:
  - friction
  - rolling_friction
  max_trials: 8
cases:
  '1':
    defect_width: 0.13
    gwl: 4.0
  '2':
    defect_width: 0.15
    gwl: 4.0
  '3':
    defect_width: 0.17
    gwl: 4.0
  '4':
    defect_width: 0.15
    gwl: 0.0
  '5':
    defect_width: 0.15
    gwl: 3.0
  '6':
    defect_width: 0.15
    gwl: 4.0
