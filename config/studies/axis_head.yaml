# The model-reading study: the default profile (burial depth to the axis) with the fixed head at the
# water table (seepage.top_boundary: head) that leakdem used before the paper's velocity inlet.
# Every case to 4.5 s (1.25 x the calibrated horizon and more) on the default's five bed seeds, so its
# packings pair with the default's; `leakdem model-reading` reads it beside results/default.
profile: axis_head
description: The default with a fixed head at the water table instead of the onset-flux
  inlet.
geometry:
  pipe_z: 1.5
particles:
  particle_scale: 3.0
bed:
  stress_cell: 0.4
leakage:
  stress_cell: 0.4
  fabric_region:
  - 2.5
  - 5.5
  - 2.0
  - 4.0
  paper_steps: 1125000.0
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
  top_boundary: head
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
