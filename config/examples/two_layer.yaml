# Example profile: a two-layer ground, a coarse fill over finer sand, in the paper's box
# (docs/manual/layers.md). Coarse and cheap (particle_scale
# 4, 4 s of leakage): it shows the keys and runs the whole chain in about a quarter of an
# hour on two cores; its claims verdicts mean nothing.
# A complete profile: config/config.yaml is not read with --configfile.
#   snakemake -j2 --configfile config/examples/two_layer.yaml
profile: two_layer
description: >-
  Paper box and pipe at particle_scale 4; fine sand (the paper's 6-9 mm disks, scaled)
  up to 2.5 m under a 1.5 m coarse fill (12-18 mm, scaled; 1900 kg/m3; its own contact
  material, calibrated on its own grains to 36 deg against the sand's 30.65); case 2 (W 0.15,
  GWL 4 m) and case 5 (W 0.15, GWL 3 m), 4 s of leakage; the water table as a fixed head.

particles:
  particle_scale: 4.0       # every layer's radii times 4
  # r_min, r_max, density: the fine sand's; the engine's reference size (mesh cells, skin)
  r_min: 0.006
  r_max: 0.009
  density: 1800.0
  layers:                   # from the bottom up
    - {name: sand, top: 2.5}                                        # m; radii and density above
    # reaches the surface (4 m); its own contact material: a rougher fill, calibrated on its
    # own grains from friction 0.5 to a direct-shear angle of 36 deg (rule calibrate_layer;
    # without calibration_target_deg it would aim at calibration.target_deg like the sand;
    # source: table2 would use 0.5 as written); sand-fill contacts mix, mu = sqrt(mu_sand mu_fill)
    - {name: fill, r_min: 0.012, r_max: 0.018, density: 1900.0, contact: {friction: 0.5},
       calibration_target_deg: 36.0}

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
