# The finest rung of the particle-size ladder that a two-core machine affords: the
# default reproduction with disks 2x the paper's size (36,500 disks a case instead of
# 16,300), everything else as config/config.yaml. The ladder (docs/runs/ladder.md)
# measures how far the default's answers are from scale 1; this profile runs the whole
# study one rung closer. About 25 CPU min per case for the first 32 paper seconds (the
# ladder's scale-2 run, 1,513 CPU s), so the eight runs of the six cases to the paper's
# 3e6 steps take about 50 CPU min each: roughly 3.5-4 hours on two cores (estimated, not
# yet run whole). Keys not given take the schema defaults
# (workflow/schemas/config.schema.yaml), which equal the package defaults. SI units.
profile: fine
description: >-
  Paper geometry and cases (Table 3) at particle_scale 2, the finest ladder rung two cores
  afford; openings scaled with the particles so each keeps the paper's opening-to-diameter
  ratio.

# The burial depth of 2.5 D read to the pipe's axis, as the default (config/config.yaml).
geometry:
  pipe_z: 1.5

particles:
  particle_scale: 2.0   # radii 12-18 mm instead of 6-9 mm

bed:
  stress_cell: 0.4      # m: about 13 mean diameters at this scale

leakage:
  stress_cell: 0.4      # m, Love-Weber cells for the stress maps and peaks
  fabric_region: [2.5, 5.5, 2.0, 4.0]   # m: from the crown to the surface, 1.5 D either side of the axis
  paper_steps: 3.0e+6   # the paper's 3e6 PFC steps, mapped to seconds by the paper-style timestep
  # Claims are read at the calibrated horizon (the baseline's domain peak 13.2 % below its
  # surge), a few seconds in: samples every 0.1 s and a snapshot every second put the
  # paper's Figure 9 b-d (1/3, 2/3 and all of the horizon) within half a second.
  output_interval: 0.1  # s
  snapshots: 13
  # The opening grows with the disks, so each keeps the paper's W/d ratio
  # (13, 15, 17 cm over the 15 mm mean diameter: 8.7, 10, 11.3).
  scale_opening_with_particles: true
  # Openings 3x wider drain 3^1.5 = 5.2x faster (Beverloo): the 62.5 s of the paper's
  # 3e6 steps become 12.0 s here, at which the pits have drained as far as the paper's.
  time_scaling: beverloo
  # Every case on five packings, as the default; the realisations beyond the first stop at 9 s,
  # about 1.5 x the calibrated horizon the ladder measured at this scale (5.9 s; an estimate
  # from the previous model, to be checked on this profile's own claims.md).
  replicates: 5
  replicate_duration: 9.0   # s

shear:
  normal_stresses: [50000.0, 100000.0, 150000.0, 200000.0]   # Pa

# Each disk's area is spread by a kernel 8 mean diameters wide before it is carried to the
# fluid cells, so the porosity field, and the answers, do not move with the mesh (the
# paper's centre binning, `porosity_method: centre`, ties them to the cell-to-grain ratio).
seepage:
  porosity_method: kernel
  kernel_diameters: 8.0  # mean diameters, side of the kernel's square support
  top_boundary: onset_flux   # the paper's velocity inlet, as the default

# The contact section (Table 2's values, the schema defaults) is where the direct-shear
# calibration starts; the bed and the cases use the micro-parameters it finds
# (results/default/calibration.h5). `contact: {source: table2}` uses Table 2 as published.
contact:
  source: calibrated
calibration:
  target_deg: 30.65     # deg, the paper's simulated direct-shear angle (Sec. 2.3)
  tol_deg: 1.0          # deg
  knobs: [friction, rolling_friction]   # moved in this order; stiffness_ratio may be added
  max_trials: 8

# Paper Table 3: opening width at the paper's scale (m), groundwater level above the
# model bottom (m; 0 = no water). Case 6 repeats case 2 and shares its artefact.
cases:
  "1": {defect_width: 0.13, gwl: 4.0}
  "2": {defect_width: 0.15, gwl: 4.0}
  "3": {defect_width: 0.17, gwl: 4.0}
  "4": {defect_width: 0.15, gwl: 0.0}
  "5": {defect_width: 0.15, gwl: 3.0}
  "6": {defect_width: 0.15, gwl: 4.0}

# The speed/accuracy study (`snakemake -j2 convergence`, not part of the default target):
# case 2 rerun with one knob at a time, each against its finest value; the baseline's
# replicates (bed seeds 1-4; how often an opening jams over bed seeds: docs/runs/jam.md) give
# the noise floor. Every run is read at its own calibrated horizon, so it lasts half its
# leakage duration (about 1.8 horizons).
convergence:
  case: "2"
  particle_scale: [5.0, 4.0, 3.0, 2.5]
  timestep_safety: [0.8, 0.5, 0.3]
  coupling_interval: [400, 100, 25]
  mesh_factor: [1.0, 0.5, 0.25]
  stress_cell: [0.4, 0.2]
  replicates: 4
  tolerance: 0.10
  duration_fraction: 0.5

# The particle-size ladder (`snakemake -j2 ladder`, not part of the default target): case
# 2 at every rung on packings of its own, each run 23 paper seconds (about twice the
# calibrated horizon) or 3 scaled seconds where that is longer (the horizon's full smoothing
# window); the rung at this profile's scale reuses the default run's cases (their
# realisations last 3.5 s = 18.2 paper s, past every reading). The change ladder (`snakemake -j2 change_ladder`)
# runs the other cases on the same packings at the cheap rungs, so that each change the
# claims judge has its own discretisation error.
ladder:
  case: "2"
  # Rungs down to 2.5 (about half an hour on two cores); finer rungs, 2 and 1.5 (about 1.7 CPU h
  # a packing at 1.5), carry the line nearer to 1 when added here. The change ladder runs
  # the four other cases at 5, 4 and 3: at 2.5 they would add 12 runs of about 400 CPU s.
  particle_scale: [5.0, 4.0, 3.0, 2.5]
  replicates: 3
  rung_replicates: {"5": 5, "4": 5, "3": 5}   # scale 3: the default run's five packings
  paper_duration: 23.0          # paper s = scaled s x particle_scale^1.5
  change_cases: ["1", "3", "4", "5"]
  change_particle_scale: [5.0, 4.0, 3.0]
  anchor_particle_scale: 1.0    # the anchor (target `anchor`): case 2 at the paper's disks, first packing
  anchor_paper_duration: 4.0    # paper s
  anchor_checkpoint_interval: 0.25   # scaled s between its checkpoints (about 12,000 steps at scale 1)
