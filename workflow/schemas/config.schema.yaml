# JSON schema (in YAML) of the workflow configuration; validated when the Snakefile loads.
# Keep keys and defaults equal to the dataclasses in src/leakdem/config/ (scene.py, run.py)
# (tests/workflow/test_schema.py checks this); the minimum / maximum / enum keywords are
# the package's LIMITS and CHOICES (src/leakdem/config/limits.py; `python -m leakdem.docs --check`
# and tests/test_config_truth.py fail when they differ).
$schema: https://json-schema.org/draft/2020-12/schema
title: leakdem workflow configuration
description: One profile of the reproduction (config/*.yaml). Keys and defaults mirror the dataclasses
  of leakdem.config; a key left out takes the default given here. SI units.
type: object
additionalProperties: false
properties:
  geometry:
    description: The model box and the pipe (m), paper Figure 4.
    type: object
    additionalProperties: false
    default: {}
    properties:
      width:
        description: box width (m)
        type: number
        exclusiveMinimum: 0
        default: 8.0
      height:
        description: box height; the levelled surface (m)
        type: number
        exclusiveMinimum: 0
        default: 4.0
      pipe_x:
        description: pipe centre, horizontal (m)
        type: number
        default: 4.0
      pipe_z:
        description: pipe centre above the model bottom (m)
        type: number
        default: 1.0
      pipe_diameter:
        description: pipe outer diameter (m)
        type: number
        exclusiveMinimum: 0
        default: 1.0
      pipe_wall_thickness:
        description: 'thickness of the pipe wall at the opening (m): 0 is a zero-thickness arc
          whose opening edges are sharp corners; t > 0 gives the opening radial faces of depth t
          and removes a grain at the bore (radius R - t)'
        type: number
        minimum: 0
        default: 0.0
  particles:
    description: Disk radii uniform in [r_min, r_max] x particle_scale (m), density (kg/m3), paper Table
      2.
    type: object
    additionalProperties: false
    default: {}
    properties:
      r_min:
        description: smallest radius at the paper's scale (m)
        type: number
        exclusiveMinimum: 0
        default: 0.006
      r_max:
        description: largest radius at the paper's scale (m)
        type: number
        exclusiveMinimum: 0
        default: 0.009
      particle_scale:
        description: factor on both radii (-); 1 = the paper's 6-9 mm disks
        type: number
        exclusiveMinimum: 0
        default: 1.0
      density:
        description: solid density rho_s (kg/m3)
        type: number
        exclusiveMinimum: 0
        default: 1800.0
      layers:
        description: 'layered ground, listed from the bottom up (default: none, uniform ground of the
          keys above); each layer has top (its top elevation, m) or thickness (m), the last may give
          neither and reach the surface; r_min, r_max (m, at the paper''s scale, times particle_scale)
          and density (kg/m3), each defaulting to the keys above; name (text). The layers must tile
          the box from 0 to geometry.height. A layer may carry contact, a mapping of contact-section
          keys overriding the contact section for its grains (a material per layer; pairs of layers
          mixed as LAMMPS pair granular does); without any, every layer uses the contact section'
        type: array
        items:
          type: object
          properties:
            name:
              description: label of the layer (text; default layer<k>)
              type: string
            top:
              description: top elevation of the layer above the model bottom (m)
              type: number
              exclusiveMinimum: 0
            thickness:
              description: thickness of the layer (m)
              type: number
              exclusiveMinimum: 0
            r_min:
              description: smallest radius at the paper's scale (m); default particles.r_min
              type: number
              exclusiveMinimum: 0
            r_max:
              description: largest radius at the paper's scale (m); default particles.r_max
              type: number
              exclusiveMinimum: 0
            density:
              description: solid density (kg/m3); default particles.density
              type: number
              exclusiveMinimum: 0
            calibration_target_deg:
              description: the direct-shear friction angle (deg) this layer's own calibration aims at (a layer
                with a contact mapping whose source is calibrated); default calibration.target_deg
              type: number
              exclusiveMinimum: 0
              exclusiveMaximum: 90
            contact:
              description: 'this layer''s own contact parameters, overriding the contact section''s for its
                grains (default {}: the section''s); keys friction (-, >= 0), rolling_friction (-, >= 0),
                stiffness_ratio (-, > 0), e_star (Pa, > 0), normal_damping, shear_damping (-, in [0, 1)),
                poisson_ratio (-, in [0, 0.5)), source (calibrated or table2; default contact.source:
                calibrated gives the layer its own direct-shear calibration, with its radii and density,
                from these values). law and dashpot_mode are one per ground (contact.law,
                contact.dashpot_mode) and refused here. Two different layers touch with the mixed model:
                geometric means, the hertz_mindlin modulus as 2 / (1/E*_i + 1/E*_j)'
              type: object
              additionalProperties: false
              default: {}
              properties:
                friction:
                  description: sliding friction coefficient of the layer's grains (-)
                  type: number
                  minimum: 0
                rolling_friction:
                  description: rolling resistance coefficient of the layer's grains (-)
                  type: number
                  minimum: 0
                stiffness_ratio:
                  description: kn / ks of the linear law (-)
                  type: number
                  exclusiveMinimum: 0
                e_star:
                  description: effective modulus E* (Pa)
                  type: number
                  exclusiveMinimum: 0
                normal_damping:
                  description: critical damping ratio of the normal dashpot (-)
                  type: number
                  minimum: 0
                  exclusiveMaximum: 1
                shear_damping:
                  description: critical damping ratio of the shear dashpot (-)
                  type: number
                  minimum: 0
                  exclusiveMaximum: 1
                poisson_ratio:
                  description: Poisson's ratio (-), read by hertz_mindlin only
                  type: number
                  minimum: 0
                  exclusiveMaximum: 0.5
                source:
                  description: 'where the layer''s friction, rolling_friction and stiffness_ratio come from:
                    calibrated (its own direct-shear calibration, artefact calibration_layer<k>.h5) or table2
                    (as written); default contact.source'
                  type: string
                  enum:
                  - calibrated
                  - table2
        default: []
  contact:
    description: The contact law and its coefficients; the default is the paper's (Table 2), PFC linear with rrlinear rolling resistance.
    type: object
    additionalProperties: false
    default: {}
    properties:
      law:
        description: 'contact law: linear (PFC linear + rrlinear, the paper''s: kn = A E* / L, ks = kn / stiffness_ratio)
          or hertz_mindlin (Hertz Fn = 4/3 E* sqrt(R*) delta^1.5, Mindlin ks = 2 (1 - nu) / (2 - nu) kn; same friction,
          rolling resistance and dashpots)'
        type: string
        enum:
        - linear
        - hertz_mindlin
        default: linear
      e_star:
        description: effective modulus E* (Pa); linear kn = A E* / L; hertz_mindlin E* = E / (2 (1 - nu^2)) of the grains
        type: number
        default: 50000000.0
      stiffness_ratio:
        description: kn / ks (-) of the linear law
        type: number
        default: 2.0
      poisson_ratio:
        description: Poisson's ratio nu of the grains (-), read by hertz_mindlin only
        type: number
        default: 0.25
      friction:
        description: sliding friction coefficient mu (-)
        type: number
        default: 0.3
      rolling_friction:
        description: rolling resistance coefficient mu_r (-)
        type: number
        default: 0.3
      normal_damping:
        description: critical damping ratio of the normal dashpot (-)
        type: number
        default: 0.2
      shear_damping:
        description: critical damping ratio of the shear dashpot (-)
        type: number
        default: 0.2
      dashpot_mode:
        description: PFC dp_mode of the dashpots
        type: string
        enum:
        - full
        - no_tension
        - slip_off
        - no_tension_slip_off
        default: full
      source:
        description: 'where friction, rolling_friction and stiffness_ratio come from: calibrated (the
          direct-shear calibration, results/<profile>/calibration.h5; the values above are its start)
          or table2 (the paper''s Table 2 as published: this section as written)'
        type: string
        enum:
        - calibrated
        - table2
        default: calibrated
  dem:
    description: DEM engine knobs.
    type: object
    additionalProperties: false
    default: {}
    properties:
      timestep_safety:
        description: timestep as a fraction of the critical step (-)
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.8
      skin_factor:
        description: Verlet skin as a fraction of the mean radius (-)
        type: number
        exclusiveMinimum: 0
        default: 0.5
      threads:
        description: 'numba threads (0: numba''s default, which the workflow sets to the rule''s threads)'
        type: integer
        minimum: 0
        default: 0
  bed:
    description: Bed generation and equilibration (paper Sec. 2, Figure 4).
    type: object
    additionalProperties: false
    default: {}
    properties:
      porosity:
        description: target 2D porosity of the interior (-)
        type: number
        minimum: 0.0931
        maximum: 0.3
        default: 0.16
      porosity_tolerance:
        description: accepted deviation from the target porosity (-)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 0.1
        default: 0.005
      local_damping:
        description: PFC local damping during generation and equilibration (-)
        type: number
        minimum: 0
        exclusiveMaximum: 1
        default: 0.7
      ratio_tolerance:
        description: mean unbalanced-force ratio that counts as equilibrium (-)
        type: number
        exclusiveMinimum: 0
        default: 0.0001
      wall_friction:
        description: 'friction coefficient of the box walls (-); 0: smooth walls'
        type: number
        minimum: 0
        default: 0.0
      fill_margin:
        description: extra fill height above the surface, removed by levelling (mean diameters)
        type: number
        default: 4.0
      expansion_steps:
        description: steps over which the radii grow to full size
        type: integer
        minimum: 1
        default: 20000
      max_steps:
        description: cap on the steps of every equilibration phase
        type: integer
        minimum: 1
        default: 400000
      interior_margin:
        description: distance from walls and pipe of the region where porosity is measured (mean diameters)
        type: number
        default: 5.0
      n_layers:
        description: colour layers, for pictures only
        type: integer
        minimum: 1
        default: 8
      stress_cell:
        description: cell size of the bed's vertical-stress map (m)
        type: number
        exclusiveMinimum: 0
        default: 0.25
      max_mean_overlap:
        description: mean overlap / radius beyond which a compacted packing counts as jammed (-)
        type: number
        default: 0.02
      seed:
        description: random seed of the packing
        type: integer
        default: 1
  shear:
    description: Direct-shear test (paper Figure 5, claim C1); one workflow job per normal stress.
    type: object
    additionalProperties: false
    default: {}
    properties:
      normal_stresses:
        description: normal stresses of the tests (Pa), at least two
        type: array
        items:
          type: number
          exclusiveMinimum: 0
        minItems: 2
        default:
        - 50000.0
        - 100000.0
        - 150000.0
        - 200000.0
      length_diameters:
        description: box length (mean diameters)
        type: number
        default: 40.0
      height_diameters:
        description: box height (mean diameters)
        type: number
        default: 20.0
      shear_velocity:
        description: velocity of the upper half (m/s)
        type: number
        exclusiveMinimum: 0
        default: 0.02
      max_displacement:
        description: shear displacement as a fraction of the box length (-)
        type: number
        exclusiveMinimum: 0
        default: 0.12
      servo_alpha:
        description: PFC servo relaxation factor (-)
        type: number
        exclusiveMinimum: 0
        default: 0.5
      servo_tolerance:
        description: normal stress held within this fraction (-)
        type: number
        exclusiveMinimum: 0
        default: 0.02
      record_every:
        description: steps between samples of the shear curve
        type: integer
        default: 200
      consolidation_steps:
        description: cap on the consolidation steps
        type: integer
        default: 200000
      rate_check:
        description: also shear the middle normal stress at half the velocity
        type: boolean
        default: true
      shear_band_diameters:
        description: shear-zone thickness used for the inertial number (mean diameters)
        type: number
        exclusiveMinimum: 0
        default: 10.0
  calibration:
    description: Direct-shear calibration of the contact micro-parameters (paper Sec. 2.3); its
      artefact feeds the bed and the cases when contact.source is calibrated.
    type: object
    additionalProperties: false
    default: {}
    properties:
      target_deg:
        description: peak friction angle to reach (deg); default the paper's simulated 30.65
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 90
        default: 30.65
      tol_deg:
        description: accepted |phi - target_deg| (deg)
        type: number
        exclusiveMinimum: 0
        default: 1.0
      knobs:
        description: micro-parameters that may move, in search order (the next is searched only when
          the previous cannot reach the target within its bounds)
        type: array
        items:
          type: string
          enum:
          - friction
          - rolling_friction
          - stiffness_ratio
        minItems: 1
        uniqueItems: true
        default:
        - friction
        - rolling_friction
      max_trials:
        description: trials at most (each shears every shear.normal_stresses)
        type: integer
        minimum: 1
        default: 8
      friction_bounds:
        description: search range [low, high] of contact.friction (-)
        type: array
        items:
          type: number
          minimum: 0
        minItems: 2
        maxItems: 2
        default:
        - 0.02
        - 2.0
      rolling_friction_bounds:
        description: search range [low, high] of contact.rolling_friction (-)
        type: array
        items:
          type: number
          minimum: 0
        minItems: 2
        maxItems: 2
        default:
        - 0.0
        - 2.0
      stiffness_ratio_bounds:
        description: search range [low, high] of contact.stiffness_ratio, kn / ks (-)
        type: array
        items:
          type: number
          exclusiveMinimum: 0
        minItems: 2
        maxItems: 2
        default:
        - 1.0
        - 4.0
  leakage:
    description: The leakage stage (paper Sec. 3).
    type: object
    additionalProperties: false
    default: {}
    properties:
      paper_steps:
        description: duration in the paper's PFC steps, mapped to seconds by the paper-style timestep
        type: number
        default: 3000000.0
      duration:
        description: duration (s); overrides paper_steps when > 0
        type: number
        minimum: 0
        default: 0.0
      output_interval:
        description: time between time-series samples (s)
        type: number
        exclusiveMinimum: 0
        default: 0.25
      snapshots:
        description: 'full snapshots (>= 4: onset, 1/3, 2/3, end)'
        type: integer
        minimum: 4
        default: 4
      checkpoint_interval:
        description: simulated time between checkpoints (s)
        type: number
        exclusiveMinimum: 0
        default: 5.0
      stress_cell:
        description: Love-Weber averaging cell (m)
        type: number
        exclusiveMinimum: 0
        default: 0.25
      stress_fine_cell:
        description: 'cell of the fine vertical-stress map recorded at every sample (m): the
          claims read their measurement circles from it'
        type: number
        exclusiveMinimum: 0
        default: 0.1
      surface_bin_diameters:
        description: surface-profile bin width (mean diameters)
        type: number
        exclusiveMinimum: 0
        default: 2.0
      fabric_region:
        description: (x0, x1, z0, z1) where the contact fabric is counted (m)
        type: array
        items:
          type: number
        minItems: 4
        maxItems: 4
        default:
        - 2.5
        - 5.5
        - 1.5
        - 4.0
      scale_opening_with_particles:
        description: multiply the opening by particle_scale, keeping the paper's opening-to-diameter ratio
        type: boolean
        default: true
      time_scaling:
        description: "none, beverloo or power: with scaled openings, divide the duration by particle_scale^1.5,
          since a 2D discharge through an opening W carries (W - k d)^1.5 (Beverloo), so the same
          fraction drains in that much less time"
        type: string
        enum: [none, beverloo, power]
        default: none
      time_exponent:
        description: 'with time_scaling power, divide the duration by particle_scale^time_exponent (-): the
          exponent measured by the particle-size ladder (snakemake -j2 ladder) instead of Beverloo''s 1.5'
        type: number
        exclusiveMinimum: 0
        default: 1.5
      settlement_threshold_diameters:
        description: settlement that counts as measurable (mean diameters)
        type: number
        exclusiveMinimum: 0
        default: 1.0
      surge_rise:
        description: fractional rise of the shoulder stress that counts as a surge (-)
        type: number
        exclusiveMinimum: 0
        default: 0.05
      replicates:
        description: independent seeds per case (one workflow job each)
        type: integer
        minimum: 1
        default: 1
      replicate_duration:
        description: simulated seconds (after the time scaling) that realisations beyond the first
          run when shorter than the leakage (0 = every realisation runs the whole leakage); the claims
          read the calibrated horizon and 1.25 x it
        type: number
        minimum: 0
        default: 0.0
      min_opening_diameters:
        description: optional stricter floor below which openings are refused (mean diameters;
          0 = off); an opening narrower than the smallest particle diameter is always refused
        type: number
        minimum: 0
        default: 0.0
      jam_ratio:
        description: openings narrower than this log a warning that jamming, not erosion, will
          govern the run (mean diameters; measured by benchmarks/bench_jamming.py)
        type: number
        exclusiveMinimum: 0
        default: 8.0
  seepage:
    description: Seepage (paper Sec. 2.2); used only by cases with gwl > 0, or by every case with top_boundary recharge.
    type: object
    additionalProperties: false
    default: {}
    properties:
      cell_far_diameters:
        description: fluid element size far from the defect (mean diameters)
        type: number
        exclusiveMinimum: 0
        default: 6.67
      cell_defect_diameters:
        description: fluid element size at the defect (mean diameters)
        type: number
        exclusiveMinimum: 0
        default: 2.0
      refine_radius:
        description: radius of the refined zone around the defect (m)
        type: number
        minimum: 0
        default: 1.0
      C0:
        description: Kozeny-Carman constant (-)
        type: number
        exclusiveMinimum: 0
        default: 5.0
      rho_w:
        description: water density (kg/m3)
        type: number
        exclusiveMinimum: 0
        default: 1000.0
      mu:
        description: water dynamic viscosity (Pa s)
        type: number
        exclusiveMinimum: 0
        default: 0.001
      n_min:
        description: lower bound on a fluid cell's porosity before it enters K (-)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.1
      n_max:
        description: upper bound on a fluid cell's porosity before it enters K (-)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.9
      porosity_method:
        description: 'how particles are binned into fluid cells: kernel (each disk spread by a
          kernel of physical width, converged with the mesh), centre (the paper''s: each disk
          to the cell holding its centre) or area (exact disk-cell overlap)'
        type: string
        enum:
        - centre
        - area
        - kernel
        default: kernel
      kernel_diameters:
        description: 'width of the porosity kernel of porosity_method kernel (side of its square
          support, mean diameters): a physical length, independent of the fluid cells'
        type: number
        exclusiveMinimum: 0
        default: 8.0
      k_layers:
        description: 'horizontal layers [z_bottom, z_top, multiplier] (m, m, -) multiplying the
          Kozeny-Carman K; cut cells take the area-weighted mean (default: none)'
        type: array
        items:
          type: array
          items: {type: number}
          minItems: 3
          maxItems: 3
        default: []
      force_model:
        description: 'seepage force on particles: the paper''s V_p gamma_w i, or with buoyancy and Darcy
          drag'
        type: string
        enum:
        - paper
        - buoyancy_drag
        default: paper
      coupling_interval:
        description: DEM steps between seepage solves
        type: integer
        minimum: 1
        default: 100
      porosity_tol:
        description: 're-solve early when a cell porosity changed by more than this since the last solve
          (-; 0: off)'
        type: number
        minimum: 0
        exclusiveMaximum: 1
        default: 0.0
      porosity_check_interval:
        description: DEM steps between porosity-change checks
        type: integer
        minimum: 1
        default: 20
      solver:
        description: linear solver of the Darcy problem
        type: string
        enum:
        - lu
        - cg-amg
        default: lu
      tolerance:
        description: relative residual of the Darcy solve (-)
        type: number
        exclusiveMinimum: 0
        maximum: 0.0001
        default: 1.0e-10
      top_boundary:
        description: 'top of the seepage domain: head (h = gwl on the water table),
          flux (the paper''s velocity inlet: a Darcy flux top_flux into the top of the saturated
          zone), onset_flux (the paper''s velocity inlet at the flux of the case''s own onset
          head solution, held for the rest of the run; no free parameter) or recharge (rain on a dry surface: top_flux enters at the ground surface, the
          whole box is the fluid domain and the case''s gwl is not used by the seepage model)'
        type: string
        enum:
        - head
        - flux
        - onset_flux
        - recharge
        default: head
      top_flux:
        description: Darcy flux into the domain through its top (m/s), read by top_boundary flux and
          recharge (> 0 there, 0 with head and onset_flux)
        type: number
        minimum: 0
        default: 0.0
      law:
        description: 'seepage flow law: darcy (i = q / K, the paper''s law, the default) or ergun
          (i = q / K + beta q^2 with Ergun''s inertial coefficient beta = 1.75 (1 - n) / (g n^3 d_p),
          solved by Picard iteration on K_eff = K / (1 + beta K |q|); for measuring where Darcy stops
          describing the water; not with a layered ground''s grain bands)'
        type: string
        enum:
        - darcy
        - ergun
        default: darcy
      ergun_tolerance:
        description: law ergun stops when the largest relative change of a cell's K_eff falls below this
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.0001
      ergun_max_iterations:
        description: law ergun's cap on linear solves per seepage update; reaching it stops the run
          with a seepage solve error
        type: integer
        minimum: 1
        default: 50
  cases:
    description: leakage cases by name (paper Table 3); cases with equal settings share one artefact and
      one job
    type: object
    minProperties: 1
    propertyNames:
      pattern: ^[A-Za-z0-9_-]+$
    additionalProperties:
      type: object
      additionalProperties: false
      description: one leakage case (paper Table 3)
      properties:
        defect_width:
          description: opening width at the paper's scale (m), at the crown unless defect_angle says
            otherwise; the model's opening is this x particle_scale when leakage.scale_opening_with_particles
          type: number
          exclusiveMinimum: 0
          default: 0.15
        gwl:
          description: groundwater level above the model bottom (m); 0 = no water
          type: number
          minimum: 0
          default: 4.0
        replicates:
          description: independent realisations of this case, each on its own bed (seed bed.seed + k);
            leave out for leakage.replicates
          type: integer
          minimum: 1
        defect_angle:
          description: where the defect_width opening is on the pipe (deg from the crown, positive towards
            +x, clockwise as drawn; 0 crown, 45 shoulder, 90 springline, 180 invert; manual, Defects away
            from the crown)
          type: number
          minimum: -180
          maximum: 180
          default: 0.0
        extra_defects:
          description: further openings of this case, [{width, angle}, ...] (width in m at the paper's scale,
            scaled like defect_width; angle in deg as defect_angle); they must not overlap; default none
          type: array
          items:
            type: object
            additionalProperties: false
            required: [width]
            properties:
              width: {type: number, exclusiveMinimum: 0}
              angle: {type: number, minimum: -180, maximum: 180, default: 0.0}
          default: []
    default:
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
  profile:
    description: name of the output folder results/<profile>/
    type: string
    pattern: ^[A-Za-z0-9_-]+$
    default: default
  sweep:
    description: parameter sweep (target `sweep`); every defect width with every water level becomes a
      case named sweep_W<width>_gwl<level>; empty lists sweep nothing
    type: object
    default: {}
    additionalProperties: false
    properties:
      defect_widths:
        description: opening widths of the parameter sweep (target `sweep`) at the paper's scale (m), scaled
          like cases.*.defect_width
        type: array
        items: {type: number, exclusiveMinimum: 0}
        uniqueItems: true
        default: []
      gwls:
        description: groundwater levels of the sweep above the model bottom (m; 0 = no water); every width
          x every level becomes a case sweep_W<w>_gwl<g> (manual, A parameter sweep)
        type: array
        items: {type: number, minimum: 0}
        uniqueItems: true
        default: []
      replicates:
        description: independent seeds per sweep case (one workflow job each; leakage.replicates applies to
          the explicit cases only)
        type: integer
        minimum: 1
        default: 1
      defect_angles:
        description: positions of the sweep's opening (deg from the crown, like cases.*.defect_angle); every
          width x level x angle becomes a case sweep_W<w>a<angle>_gwl<g> (no a<angle> at 0); empty keeps every
          point at the crown
        type: array
        items: {type: number, minimum: -180, maximum: 180}
        uniqueItems: true
        default: []
  convergence:
    description: the speed/accuracy study (target `convergence`); one knob varied at a time on one case
    type: object
    default: {}
    additionalProperties: false
    properties:
      case:
        description: name of the case to vary (a key of cases; it needs water)
        type: string
        default: '2'
      particle_scale:
        description: disk-size multipliers to run (-); the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [5.0, 4.0, 3.0, 2.5]
      timestep_safety:
        description: fractions of the critical timestep to run (-); the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        default: [0.8, 0.5, 0.3]
      coupling_interval:
        description: DEM steps between seepage solves to run; the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: integer, minimum: 1}
        default: [400, 100, 25]
      mesh_factor:
        description: multipliers of both fluid-cell sizes (seepage.cell_far_diameters and
          cell_defect_diameters) to run (-); the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [1.0, 0.5]
      kernel_diameters:
        description: porosity-kernel widths to run (mean diameters; only with
          seepage.porosity_method kernel); the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [2.0, 4.0, 8.0]
      stress_cell:
        description: Love-Weber cell sizes to run (m); the smallest is the reference; [] leaves the knob out
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [0.4, 0.2]
      replicates:
        description: realisations of the baseline (bed seeds bed.seed, bed.seed + 1, ...); the spread of
          those whose opening flowed is the noise floor
        type: integer
        minimum: 2
        default: 3
      tolerance:
        description: accepted relative deviation from the finest setting (-)
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.1
      duration_fraction:
        description: 'fraction of each run''s own leakage duration that the study runs (-; 1: all of it);
          every run is read at its own calibrated horizon, so it needs only a margin past it'
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 1.0
  ladder:
    description: 'the particle-size ladder (target `ladder`): one case run at a series of particle scales
      down to the paper''s disks, several packings per rung, each read at its own calibrated horizon
      (matched state) and at a matched paper time; it fits the time law and carries every result to scale 1'
    type: object
    default: {}
    additionalProperties: false
    properties:
      case:
        description: name of the case to run (a key of cases; it needs water)
        type: string
        default: '2'
      particle_scale:
        description: the rungs' disk-size multipliers (-; 1 is the paper's disks), at least three distinct
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 3
        default: [5.0, 4.0, 3.0, 2.5, 2.0, 1.5]
      replicates:
        description: packings per rung (bed seeds bed.seed, bed.seed + 1, ...); a jammed one is counted apart
        type: integer
        minimum: 1
        default: 3
      rung_replicates:
        description: 'packings of single rungs, overriding replicates (particle scale as a string -> count,
          e.g. {"1.5": 1})'
        type: object
        additionalProperties: {type: integer, minimum: 1}
        default: {}
      paper_duration:
        description: 'length of every run in the paper''s seconds (scaled time x particle_scale^1.5 under
          Beverloo''s law); it must pass every rung''s own calibrated horizon'
        type: number
        exclusiveMinimum: 0
        default: 28.0
      anchor_particle_scale:
        description: 'particle scale of the anchor (target `anchor`): the ladder''s case, first packing, at
          the paper''s disks (1) or near them, run for anchor_paper_duration and compared, time by time, with
          what the ladder predicts there'
        type: number
        exclusiveMinimum: 0
        default: 1.0
      anchor_paper_duration:
        description: length of the anchor run in the paper's seconds (s)
        type: number
        exclusiveMinimum: 0
        default: 4.0
      anchor_checkpoint_interval:
        description: 'scaled seconds between the anchor''s checkpoints (s); at scale 1 a checkpoint every 0.25 s
          is about 12,000 steps of 146k disks, minutes of work kept when the run is stopped'
        type: number
        exclusiveMinimum: 0
        default: 0.25
      change_cases:
        description: 'cases run beside ladder.case on the same packings at the rungs change_particle_scale
          (target `change_ladder`): each change between two cases the claims judge is read per packing at
          every rung and carried to scale 1, so its own discretisation error replaces none borrowed'
        type: array
        items: {type: string}
        default: []
      change_particle_scale:
        description: the rungs of particle_scale the change ladder runs (at least two when change_cases is set)
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: []
  description:
    description: free text describing the profile, copied into the report
    type: string
    default: ''
  overwrite:
    description: replace the artefacts of results/<profile>/ although they were made with other
      settings (give it on the command line, --config overwrite=true; never recorded)
    type: boolean
    default: false
