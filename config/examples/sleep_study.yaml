# Overlay (read after config/config.yaml): the convergence study of the sleep knob alone,
# against the baseline's replicates (README, "Sleeping bodies against the noise floor").
#   snakemake -j2 convergence --configfile config/config.yaml config/examples/sleep_study.yaml
# Its own profile name keeps the default's results as they are. A knob given as [] is
# left out of the study.
profile: sleep_study
convergence:
  particle_scale: []
  timestep_safety: []
  coupling_interval: []
  mesh_factor: []
  stress_cell: []
  sleep_factor: [0.0, 0.5, 1.0, 2.0]
