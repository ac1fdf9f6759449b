# The uniform counterpart of config/examples/two_layer.yaml: the same profile with the
# fine sand up to the surface (no particles.layers), for comparison (docs/manual/layers.md;
# python -m leakdem.studies.layered results/two_layer results/two_layer_uniform).
# A complete profile: config/config.yaml is not read with --configfile.
#   snakemake -j2 --configfile config/examples/two_layer_uniform.yaml
profile: two_layer_uniform
description: >-
  Paper box and pipe at particle_scale 4, uniform fine sand (the paper's 6-9 mm disks,
  scaled) to the surface: the uniform counterpart of two_layer; cases 2 and 5, 4 s.

particles:
  particle_scale: 4.0       # radii times 4
  # the fine sand of two_layer, up to the surface
  r_min: 0.006
  r_max: 0.009
  density: 1800.0

bed:
  stress_cell: 0.4          # m

shear:                      # a small calibration: exercises the chain, not a calibration study
  normal_stresses: [50000.0, 100000.0]   # Pa
  length_diameters: 24.0
  height_diameters: 12.0
  max_displacement: 0.05
  consolidation_steps: 50000
  rate_check: false

contact:
  source: calibrated

calibration:
  max_trials: 2
  tol_deg: 2.0

leakage:
  duration: 4.0             # s of leakage (overrides paper_steps)
  time_scaling: none
  scale_opening_with_particles: true   # W = 0.15 m x 4 = 0.6 m, 10 fine-sand diameters
  output_interval: 0.1      # s
  checkpoint_interval: 1.0  # s
  snapshots: 4
  stress_cell: 0.4          # m
  replicates: 1

seepage:
  top_boundary: head        # h = GWL on the water table (the default); flux or recharge: top_flux m/s

cases:
  "2": {defect_width: 0.15, gwl: 4.0}
  "5": {defect_width: 0.15, gwl: 3.0}
