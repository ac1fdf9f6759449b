# The default reproduction with the paper's burial depth read to the pipe's crown: crown
# 2.5 m below the surface (axis at z = 1.0 m), the reading leakdem used before the
# laboratory model's geometry settled it to the axis (config/config.yaml). Everything else
# as the default profile. Keys not given take the schema defaults (workflow/schemas/config.schema.yaml),
# which equal the package defaults. SI units.
profile: crown
description: >-
  Paper geometry and cases (Table 3) at particle_scale 3 with the burial depth read to the
  pipe's crown (axis at z = 1.0 m); otherwise the default profile.

# The burial depth of 2.5 m (2.5 D) read to the crown: axis at z = 1.0 m, crown at 1.5 m.
geometry:
  pipe_z: 1.0

particles:
  particle_scale: 3.0   # radii 18-27 mm instead of 6-9 mm

bed:
  stress_cell: 0.4      # m: about 9 mean diameters, so each cell averages ~80 disks

leakage:
  stress_cell: 0.4      # m, Love-Weber cells for the stress maps and peaks
  fabric_region: [2.5, 5.5, 1.5, 4.0]   # m: from the crown to the surface, 1.5 D either side of the axis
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
  # Every case runs on the same five packings (bed seeds 1-5), so a change between two cases
  # is read per packing. The first runs the whole paper-steps duration; the others stop at
  # 4.5 s, past 1.25 x the calibrated horizon, the latest reading the claims take.
  replicates: 5
  replicate_duration: 4.5   # s

shear:
  normal_stresses: [50000.0, 100000.0, 150000.0, 200000.0]   # Pa

# Each disk's area is spread by a kernel 8 mean diameters wide before it is carried to the
# fluid cells, so the porosity field, and the answers, do not move with the mesh (the
# paper's centre binning, `porosity_method: centre`, ties them to the cell-to-grain ratio).
seepage:
  porosity_method: kernel
  kernel_diameters: 8.0  # mean diameters, side of the kernel's square support
  # The paper's "velocity inlet at the top of the flow field": the Darcy flux of each case's
  # own onset head solution, held from then on (no free parameter). A fixed head at the water
  # table (top_boundary: head) lets the inflow grow past what the opening can pass.
  top_boundary: onset_flux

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

