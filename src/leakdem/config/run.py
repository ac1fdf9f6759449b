"""A whole run: the cases of Table 3, the calibration, the sweep, the leakage stage and
the seepage sections, ``RunConfig`` which holds them with the scene, the seepage
parameters of one case and the loader of a profile (``load_profile``)."""

import dataclasses
import math
from dataclasses import dataclass, field


from ..errors import ConfigError


from .limits import LIMITS, check_limits, section_from_dict
from .scene import SceneConfig, ShearConfig, load_yaml, paper_timestep


# Paper Table 3: (defect width W at the paper's scale, m; groundwater level, m).
PAPER_CASES = {
    "1": {"defect_width": 0.13, "gwl": 4.0},
    "2": {"defect_width": 0.15, "gwl": 4.0},
    "3": {"defect_width": 0.17, "gwl": 4.0},
    "4": {"defect_width": 0.15, "gwl": 0.0},
    "5": {"defect_width": 0.15, "gwl": 3.0},
    "6": {"defect_width": 0.15, "gwl": 4.0},
}


@dataclass(frozen=True)
class CaseSpec:
    """One leakage case: opening width at the paper's scale (m), groundwater level (m
    above the model bottom; 0 = no water).

    defect_angle : where the opening is on the pipe (deg from the crown, positive towards
    +x: 0 crown, 45 right shoulder, 90 springline, 180 invert; ``leakdem.defects``);
    extra_defects : further openings ``[{width, angle}, ...]`` (m at the paper's scale,
    scaled like defect_width; deg), stored as ``((width, angle), ...)``."""

    defect_width: float = 0.15
    gwl: float = 4.0
    defect_angle: float = 0.0
    extra_defects: tuple = ()

    def __post_init__(self):
        if not self.defect_width > 0:
            raise ConfigError("case.defect_width", self.defect_width, "an opening width > 0 m")
        if self.gwl < 0:
            raise ConfigError("case.gwl", self.gwl, "a groundwater level >= 0 m (0 = no water)")
        check_limits("cases", self)
        # +180 and -180 are the same point (the invert): one spelling, one artefact.
        object.__setattr__(self, "defect_angle", 180.0 if self.defect_angle == -180.0 else float(self.defect_angle))
        extra = []
        if not isinstance(self.extra_defects, (list, tuple)):
            raise ConfigError("case.extra_defects", self.extra_defects, "a list of {width: m > 0, angle: deg}")
        for d in self.extra_defects:
            pair = _defect_pair(d)
            if pair is None:
                raise ConfigError("case.extra_defects", d, "a list of {width: m > 0, angle: deg in [-180, 180]}")
            extra.append(pair)
        object.__setattr__(self, "extra_defects", tuple(extra))

    def defects(self) -> list:
        """``[(width at the paper's scale m, angle deg), ...]``: the main opening first."""
        return [(self.defect_width, self.defect_angle), *self.extra_defects]

    @property
    def crown_only(self) -> bool:
        """One opening, at the crown: the paper's scene (every claim applies)."""
        return self.defect_angle == 0.0 and not self.extra_defects


def _defect_pair(d):
    """``(width, angle)`` of one ``{width, angle}`` mapping (or pair), None when malformed."""
    if isinstance(d, dict):
        if set(d) - {"width", "angle"} or "width" not in d:
            return None
        w, a = d["width"], d.get("angle", 0.0)
    elif isinstance(d, (list, tuple)) and len(d) == 2:
        w, a = d
    else:
        return None
    for v in (w, a):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return None
    if not w > 0 or not LIMITS["cases.defect_angle"].ok(a):
        return None
    return float(w), (180.0 if a == -180.0 else float(a))


# The contact micro-parameters the direct-shear calibration may move (config
# calibration.knobs), and the angle the paper's PFC model reached (Sec. 2.3).
CALIBRATION_KNOBS = ("friction", "rolling_friction", "stiffness_ratio")
PAPER_SIMULATED_ANGLE_DEG = 30.65


@dataclass(frozen=True)
class CalibrationConfig:
    """The direct-shear calibration of the contact micro-parameters (paper Sec. 2.3: the
    micro-parameters were adjusted until the simulated direct-shear angle matched).

    target_deg : peak friction angle to reach (deg; default the paper's simulated 30.65);
    tol_deg : accepted ``|phi - target|`` (deg); knobs : the micro-parameters that may move,
    searched in this order (each only if the previous one cannot reach the target within
    its bounds); max_trials : trials at most (each shears every shear.normal_stresses);
    friction_bounds, rolling_friction_bounds, stiffness_ratio_bounds : (low, high) search
    range of each knob (-). The search starts from the contact section's values.
    """

    target_deg: float = PAPER_SIMULATED_ANGLE_DEG
    tol_deg: float = 1.0
    knobs: tuple = ("friction", "rolling_friction")
    max_trials: int = 8
    friction_bounds: tuple = (0.02, 2.0)
    rolling_friction_bounds: tuple = (0.0, 2.0)
    stiffness_ratio_bounds: tuple = (1.0, 4.0)

    def __post_init__(self):
        check_limits("calibration", self)
        if not isinstance(self.knobs, (list, tuple)):
            raise ConfigError("calibration.knobs", self.knobs,
                              f"a list of distinct knobs from {list(CALIBRATION_KNOBS)}")
        knobs = tuple(self.knobs)
        if not knobs:
            raise ConfigError("calibration.knobs", list(knobs),
                              f"a non-empty list of distinct knobs from {list(CALIBRATION_KNOBS)}")
        for k in knobs:
            if k not in CALIBRATION_KNOBS:
                raise ConfigError("calibration.knobs", k, f"one of {list(CALIBRATION_KNOBS)}")
        if len(set(knobs)) != len(knobs):
            raise ConfigError("calibration.knobs", list(knobs), "distinct knobs (each searched once)")
        object.__setattr__(self, "knobs", knobs)
        for name in CALIBRATION_KNOBS:
            key = f"calibration.{name}_bounds"
            b = getattr(self, f"{name}_bounds")
            ok = (isinstance(b, (list, tuple)) and len(b) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                      and math.isfinite(v) for v in b))
            if not ok or not (b[0] >= 0.0 and b[1] > b[0]) or (name == "stiffness_ratio" and not b[0] > 0):
                raise ConfigError(key, list(b), "two finite numbers [low, high] with 0 <= low < high"
                                  + (" and low > 0" if name == "stiffness_ratio" else ""))
            object.__setattr__(self, f"{name}_bounds", (float(b[0]), float(b[1])))

    def bounds(self, knob: str) -> tuple:
        return getattr(self, f"{knob}_bounds")

    @classmethod
    def from_dict(cls, data) -> "CalibrationConfig":
        return section_from_dict(cls, data, "calibration")


@dataclass(frozen=True)
class SweepConfig:
    """A parameter sweep: every opening in ``defect_widths`` (m, at the paper's scale,
    like ``cases.*.defect_width``) with every groundwater level in ``gwls`` (m) becomes a
    case named ``sweep_W<width>_gwl<level>``, run ``replicates`` times. Empty lists (the
    default) sweep nothing. Checks against the box and the pipe are in ``RunConfig``."""

    defect_widths: tuple = ()
    gwls: tuple = ()
    replicates: int = 1
    # deg from the crown (cases.*.defect_angle); empty: every point at the crown
    defect_angles: tuple = ()

    def __post_init__(self):
        if not isinstance(self.defect_angles, (list, tuple)):
            raise ConfigError("sweep.defect_angles", self.defect_angles, "a list of angles (deg)")
        for a in self.defect_angles:
            if not LIMITS["cases.defect_angle"].ok(a):
                raise ConfigError("sweep.defect_angles", a,
                                  "angles in [-180, 180] deg from the crown (positive towards +x)")
        angles = tuple(180.0 if float(a) == -180.0 else float(a) for a in self.defect_angles)
        if len(set(angles)) != len(angles):
            raise ConfigError("sweep.defect_angles", list(self.defect_angles), "distinct angles (-180 = 180)")
        if angles and not (self.defect_widths and self.gwls):
            raise ConfigError("sweep.defect_angles", list(angles),
                              "angles only with sweep.defect_widths and sweep.gwls given")
        object.__setattr__(self, "defect_angles", angles)
        for k in ("defect_widths", "gwls"):
            for v in getattr(self, k):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ConfigError(f"sweep.{k}", v, "a list of finite numbers (m)")
        object.__setattr__(self, "defect_widths", tuple(float(v) for v in self.defect_widths))
        object.__setattr__(self, "gwls", tuple(float(v) for v in self.gwls))
        if self.active:
            for k in ("defect_widths", "gwls"):
                values = getattr(self, k)
                if not values:
                    raise ConfigError(f"sweep.{k}", list(values),
                                      "a non-empty list when the other sweep list is given")
                if len(set(values)) != len(values):
                    raise ConfigError(f"sweep.{k}", list(values), "distinct values")
        for w in self.defect_widths:
            if not w > 0:
                raise ConfigError("sweep.defect_widths", w, "opening widths > 0 m")
        for g in self.gwls:
            if g < 0:
                raise ConfigError("sweep.gwls", g, "groundwater levels >= 0 m (0 = no water)")
        check_limits("sweep", self)

    @property
    def active(self) -> bool:
        return bool(self.defect_widths or self.gwls)

    def cases(self) -> dict:
        """``{name: CaseSpec}``, openings outer, water levels, then angles inner, in the
        given order."""
        from ..naming import sweep_case_name
        return {sweep_case_name(w, g, a): CaseSpec(defect_width=w, gwl=g, defect_angle=a)
                for w in self.defect_widths for g in self.gwls for a in (self.defect_angles or (0.0,))}


@dataclass(frozen=True)
class LeakageConfig:
    """The leakage stage (Sec. 3).

    paper_steps : duration in the paper's PFC steps, mapped to seconds through the
    paper-style timestep (0.8 x the critical step of the paper's smallest disk, for any
    dem.timestep_safety);
    duration : seconds, overrides paper_steps when > 0; output_interval : s between
    time-series samples; snapshots : number of full snapshots (>= 4: onset, 1/3, 2/3,
    end); checkpoint_interval : s of simulated time between checkpoints; stress_cell :
    Love-Weber averaging cell (m); stress_fine_cell : cell (m) of a second, fine map of the
    per-cell contact-stress sums recorded at every sample, from which measurement circles
    of any radius are read after the run; surface_bin_diameters : surface-profile bin width in
    mean diameters; fabric_region : (x0, x1, z0, z1) m where contact fabric is counted;
    scale_opening_with_particles : multiply the opening by particle_scale, keeping the
    paper's opening-to-diameter ratio; time_scaling : ``none``, ``beverloo`` (with scaled
    openings, the duration is divided by particle_scale^1.5: a 2D discharge through an
    opening carries (W - k d)^1.5, so scaled openings drain the same fraction that much
    sooner) or ``power`` (divided by particle_scale^time_exponent, the exponent measured by
    the particle-size ladder, ``snakemake -j2 ladder``); time_exponent : that exponent (-;
    used by ``power`` only); settlement_threshold_diameters : settlement that
    counts as measurable (stage detection, lead time); surge_rise : fractional rise of the
    shoulder stress that counts as a surge; replicates : independent seeds per case;
    replicate_duration : simulated s (after the time scaling) that realisations beyond the
    first run, when shorter than the leakage (0: all run the whole leakage); the claims are
    read at the calibrated horizon and 1.25 x it, which the first realisation alone need
    not outlast;
    min_opening_diameters : an optional stricter floor, in mean diameters, below which
    openings are refused (0: off; an opening narrower than the smallest particle diameter
    is always refused, as no particle can pass it); jam_ratio : openings narrower than this
    many mean diameters log a warning that arches will jam them, so jamming rather than
    erosion governs the run.
    """

    paper_steps: float = 3.0e6
    duration: float = 0.0
    output_interval: float = 0.25
    snapshots: int = 4
    checkpoint_interval: float = 5.0
    stress_cell: float = 0.25
    stress_fine_cell: float = 0.1
    surface_bin_diameters: float = 2.0
    fabric_region: tuple = (2.5, 5.5, 1.5, 4.0)
    scale_opening_with_particles: bool = True
    time_scaling: str = "none"
    time_exponent: float = 1.5
    settlement_threshold_diameters: float = 1.0
    surge_rise: float = 0.05
    replicates: int = 1
    replicate_duration: float = 0.0
    min_opening_diameters: float = 0.0
    # Measured by benchmarks/bench_jamming.py (dry 1.6 m x 0.8 m box, 0.4 m pipe, 2x disks,
    # five beds): openings of W/d 1-5 jammed after a few grains (bar a trickle at 3), 6 and 7
    # jammed on one bed in five, 8 to 12 flowed on every bed.
    jam_ratio: float = 8.0

    def __post_init__(self):
        if not self.paper_steps > 0 and not self.duration > 0:
            raise ConfigError("leakage.paper_steps", self.paper_steps, "a step count > 0 (or leakage.duration > 0)")
        check_limits("leakage", self)
        fr = self.fabric_region
        if len(fr) != 4 or not (fr[0] < fr[1] and fr[2] < fr[3]):
            raise ConfigError("leakage.fabric_region", fr, "(x0, x1, z0, z1) with x0 < x1 and z0 < z1")


@dataclass(frozen=True)
class SeepageConfig:
    """Seepage knobs (Sec. 2.2); geometry, water table and opening come from the case.

    cell_far_diameters, cell_defect_diameters : fluid element size far from and at the
    defect, in mean particle diameters; coupling_interval : DEM steps between solves;
    porosity_tol : also re-solve when a cell's porosity changed by more than this since
    the last solve (0: off; checked every porosity_check_interval steps); top_boundary :
    head (h = gwl on the water table), flux (the paper's velocity inlet: top_flux m/s into
    the top of the saturated zone), onset_flux (the paper's velocity inlet at the inflow of
    the case's own onset head solution, held from then on) or recharge (top_flux m/s entering at the ground
    surface); law : darcy (the paper's, default) or ergun (Darcy plus Ergun's inertial
    term, by Picard iteration to a relative change of K_eff below ergun_tolerance within
    ergun_max_iterations solves); the remaining keys are those of
    ``leakdem.seepage.SeepageParams``.
    """

    cell_far_diameters: float = 6.67
    cell_defect_diameters: float = 2.0
    refine_radius: float = 1.0
    C0: float = 5.0
    rho_w: float = 1000.0
    mu: float = 1e-3
    n_min: float = 0.10
    n_max: float = 0.90
    porosity_method: str = "kernel"
    kernel_diameters: float = 8.0
    k_layers: tuple = ()
    force_model: str = "paper"
    coupling_interval: int = 100
    porosity_tol: float = 0.0
    porosity_check_interval: int = 20
    solver: str = "lu"
    tolerance: float = 1e-10
    top_boundary: str = "head"
    top_flux: float = 0.0
    law: str = "darcy"
    ergun_tolerance: float = 1e-4
    ergun_max_iterations: int = 50

    def __post_init__(self):
        check_limits("seepage", self)
        if (self.top_boundary in ("head", "onset_flux")) != (self.top_flux == 0):
            raise ConfigError("seepage.top_flux", self.top_flux,
                              f"a flux > 0 m/s with seepage.top_boundary flux or recharge, 0 with head or "
                              f"onset_flux (seepage.top_boundary is {self.top_boundary})")
        if not self.n_min < self.n_max:
            raise ConfigError("seepage.n_min", self.n_min,
                              f"a porosity bound below seepage.n_max = {self.n_max} (0 < n_min < n_max < 1)")
        if self.k_layers:
            from ..seepage.layers import check_layers
            try:
                check_layers(self.k_layers)
            except (ValueError, TypeError) as exc:
                raise ConfigError("seepage.k_layers", list(self.k_layers),
                                  f"[z_bottom, z_top, multiplier] triples ({exc})") from None


@dataclass(frozen=True)
class RunConfig:
    """A whole run: scene sections, the leakage stage, seepage, and the cases."""

    scene: SceneConfig
    leakage: LeakageConfig
    seepage: SeepageConfig
    cases: dict  # the explicit cases, then the sweep's
    sweep: SweepConfig = field(default_factory=SweepConfig)
    case_replicates: dict = field(default_factory=dict)  # name -> realisations, where a case sets its own
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)
    shear: ShearConfig = field(default_factory=ShearConfig)

    SECTIONS = ("geometry", "particles", "contact", "dem", "bed", "shear", "calibration", "leakage",
                "seepage", "cases", "profile", "sweep", "convergence", "ladder", "description", "overwrite")

    @classmethod
    def from_dict(cls, data: dict) -> "RunConfig":
        data = dict(data or {})
        for key in data:
            if key not in cls.SECTIONS:
                raise ConfigError(key, data[key], f"one of the sections {sorted(cls.SECTIONS)}")
        cases_raw = data.get("cases", PAPER_CASES)
        if not isinstance(cases_raw, dict) or not cases_raw:
            raise ConfigError("cases", cases_raw, "a mapping of case names to {defect_width, gwl}")
        # A case may ask for its own number of realisations (the baseline's spread is the
        # noise floor of the trend claims); it is not part of the case's physics.
        case_reps = {}
        for k, v in cases_raw.items():
            if isinstance(v, dict) and "replicates" in v:
                n = v["replicates"]
                if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                    raise ConfigError(f"cases.{k}.replicates", n, "an integer >= 1 (realisations, each on its own bed)")
                case_reps[str(k)] = n
        cases = {}
        for k, v in cases_raw.items():
            try:
                cases[str(k)] = section_from_dict(CaseSpec, {a: b for a, b in v.items() if a != "replicates"}
                                                  if isinstance(v, dict) else v, f"cases.{k}")
            except ConfigError as exc:
                if exc.key not in ("cases.defect_angle", "case.extra_defects"):
                    raise
                # name the case: cases.<name>.defect_angle, cases.<name>.extra_defects
                raise ConfigError(f"cases.{k}.{exc.key.split('.')[-1]}", exc.value, exc.allowed) from None
        sweep = section_from_dict(SweepConfig, data.get("sweep"), "sweep")
        # A profile may name a sweep case itself (the workflow's effective config does
        # not, but a hand-written one might); only with the sweep's own settings.
        for name, spec in sweep.cases().items():
            if cases.setdefault(name, spec) != spec:
                raise ConfigError(f"cases.{name}", dataclasses.asdict(cases[name]),
                                  f"the sweep's settings for this name ({dataclasses.asdict(spec)}) "
                                  "or another case name")
        run = cls(scene=SceneConfig.from_dict(data),
                  leakage=section_from_dict(LeakageConfig, data.get("leakage"), "leakage"),
                  seepage=section_from_dict(SeepageConfig, data.get("seepage"), "seepage"),
                  cases=cases, sweep=sweep, case_replicates=case_reps,
                  calibration=CalibrationConfig.from_dict(data.get("calibration")),
                  shear=ShearConfig.from_dict(data.get("shear")))
        g = run.scene.geometry
        run._check_sweep()
        sweep_names = set(sweep.cases())
        for name, c in cases.items():
            w = run.opening_width(c)
            if w >= g.pipe_diameter:
                raise ConfigError(f"cases.{name}.defect_width", c.defect_width,
                                  f"an opening narrower than the pipe ({g.pipe_diameter} m) after scaling "
                                  f"by particle_scale ({w:.3g} m here)")
            if c.gwl > g.height:
                raise ConfigError(f"cases.{name}.gwl", c.gwl, f"a level within the box (<= {g.height} m)")
            run._check_openings(name, c)
            if name not in sweep_names:  # the sweep's openings were checked by their sweep key
                floor = run.min_opening()
                if w < floor:
                    lk, pc = run.leakage, run.scene.particles
                    raise ConfigError(
                        f"cases.{name}.defect_width", c.defect_width,
                        f"a model opening of at least {floor:.3g} m (the smallest particle diameter, "
                        f"{2.0 * pc.radius_range[0]:.3g} m, or leakage.min_opening_diameters = "
                        f"{lk.min_opening_diameters} mean diameters); the model opening is {w:.3g} m, which "
                        f"no particle can pass: it is jammed from the start")
            # Every case's seepage model is built now, so a value the seepage model refuses
            # (n_min above n_max, a water table a hair above the crown, ...) fails when the
            # profile loads, before the first job.
            run.case_seepage_params(name)
        return run

    def openings(self, case: CaseSpec) -> list:
        """``[(model width m, angle deg), ...]`` of a case's openings, the main one first."""
        scale = self.opening_width(CaseSpec(defect_width=1.0))
        return [(w * scale, a) for w, a in case.defects()]

    def _check_openings(self, name: str, c: CaseSpec) -> None:
        """The extra openings against the pipe and the grains (the main one's checks name
        defect_width), and no two openings overlapping."""
        from ..defects import solid_arcs
        g = self.scene.geometry
        for k, (w, _) in enumerate(self.openings(c)[1:]):
            if not self.min_opening() <= w < g.pipe_diameter:
                raise ConfigError(f"cases.{name}.extra_defects", list(c.extra_defects),
                                  f"openings of at least {self.min_opening():.3g} m and narrower than the pipe "
                                  f"({g.pipe_diameter} m) after scaling; opening {k + 1} is {w:.3g} m")
        if c.extra_defects:
            try:
                solid_arcs(self.openings(c), g.pipe_radius)
            except ValueError as exc:
                raise ConfigError(f"cases.{name}.extra_defects", list(c.extra_defects),
                                  f"openings that do not overlap each other or the main one ({exc})") from None

    def min_opening(self) -> float:
        """The narrowest model opening accepted (m): the smallest disk's diameter, or
        leakage.min_opening_diameters mean diameters when that is more."""
        pc = self.scene.particles
        return max(self.leakage.min_opening_diameters * pc.mean_diameter, 2.0 * pc.radius_range[0])

    def case_seepage_params(self, name: str):
        """The seepage model's parameters of case ``name`` (``seepage_params``), a refusal
        of the seepage model turned into a ``ConfigError`` naming the config key."""
        from ..seepage.coupling import SeepageParamError
        case = self.cases[name]
        try:
            return seepage_params(self, case, self.opening_width(case))
        except SeepageParamError as exc:
            key, value = _seepage_key(self, name, str(exc))
            raise ConfigError(key, value, f"a value the seepage model accepts for case {name} ({exc})") from None

    def _check_sweep(self):
        """The sweep's values against the box and the pipe, named by their sweep key (the
        per-case checks would name a generated case the user never wrote)."""
        g = self.scene.geometry
        # No particle passes an opening narrower than the smallest disk; a configured
        # floor in mean diameters may ask for more.
        min_w = self.min_opening()
        for w in self.sweep.defect_widths:
            model_w = self.opening_width(CaseSpec(defect_width=w))
            if model_w >= g.pipe_diameter:
                raise ConfigError("sweep.defect_widths", w,
                                  f"openings narrower than the pipe ({g.pipe_diameter} m) after scaling "
                                  f"by particle_scale ({model_w:.3g} m here)")
            # Refused here, not only when the case starts, so a sweep fails before any
            # job is submitted.
            if model_w < min_w:
                raise ConfigError("sweep.defect_widths", w,
                                  f"openings of at least {min_w:.3g} m in the model (the smallest disk, "
                                  f"or leakage.min_opening_diameters mean diameters); this one is {model_w:.3g} m")
        for lvl in self.sweep.gwls:
            if lvl > g.height:
                raise ConfigError("sweep.gwls", lvl, f"levels within the box (<= {g.height} m)")

    def replicates_of(self, name: str) -> int:
        """Realisations of case ``name``: its own ``replicates``, else leakage.replicates
        (sweep.replicates for a sweep case)."""
        if name in self.case_replicates:
            return self.case_replicates[name]
        if name in self.sweep.cases():
            return self.sweep.replicates
        return self.leakage.replicates

    def bed_seed(self, replicate: int) -> int:
        """The bed seed of realisation ``replicate``: each is its own packing."""
        return self.scene.bed.seed + int(replicate)

    def sweep_cases(self) -> dict:
        """``{name: CaseSpec}`` of the sweep alone (empty without a sweep)."""
        return {name: self.cases[name] for name in self.sweep.cases()}

    def opening_width(self, case: CaseSpec) -> float:
        """The model's opening (m): scaled with the particles when so configured."""
        scale = self.scene.particles.particle_scale if self.leakage.scale_opening_with_particles else 1.0
        return case.defect_width * scale

    def duration(self, replicate: int = 0) -> float:
        """Leakage duration (s), after the optional Beverloo time scaling; realisation
        ``replicate`` > 0 stops at leakage.replicate_duration when that is shorter."""
        lk = self.leakage
        base = lk.duration if lk.duration > 0 else lk.paper_steps * paper_timestep(self.scene)
        full = base / self.time_factor()
        if int(replicate) > 0 and lk.replicate_duration > 0:
            return min(full, lk.replicate_duration)
        return full

    def time_factor(self) -> float:
        """How much faster than the paper the scaled openings drain (1: no scaling)."""
        lk = self.leakage
        if lk.scale_opening_with_particles and lk.time_scaling in ("beverloo", "power"):
            exponent = 1.5 if lk.time_scaling == "beverloo" else lk.time_exponent
            return self.scene.particles.particle_scale ** exponent
        return 1.0


# SeepageParams keys that are not seepage-section keys: where they come from.
_SEEPAGE_SOURCE = {"width": "geometry.width", "height": "geometry.height", "xc": "geometry.pipe_x",
                   "zc": "geometry.pipe_z", "rp": "geometry.pipe_diameter", "h_far": "seepage.cell_far_diameters",
                   "h_defect": "seepage.cell_defect_diameters", "d_p": "particles.r_min"}


def _seepage_key(run: "RunConfig", name: str, message: str):
    """The config key (and its value) behind a refusal of the seepage model."""
    import re
    m = re.search(r"seepage\.(\w+) =", message)
    field_ = m.group(1) if m else ""
    if field_ in ("gwl", "defect_width"):
        return f"cases.{name}.{field_}", getattr(run.cases[name], field_)
    key = _SEEPAGE_SOURCE.get(field_, f"seepage.{field_}" if field_ else f"cases.{name}")
    section, _, k = key.partition(".")
    obj = {"geometry": run.scene.geometry, "particles": run.scene.particles, "seepage": run.seepage}.get(section)
    if obj is not None and hasattr(obj, k):
        return key, getattr(obj, k)
    return key, dataclasses.asdict(run.cases[name])


def seepage_params(run: RunConfig, case: CaseSpec, width: float):
    """The seepage model's parameters for a case whose model opening is ``width`` (m); mesh
    sizes scale with the particles.

    Keys that ``SeepageConfig`` and ``SeepageParams`` share pass through by name; geometry,
    water table and opening come from the scene and the case. Raises the seepage model's
    ``SeepageParamError`` (``RunConfig.case_seepage_params`` names the config key)."""
    from ..seepage.coupling import SeepageParams
    g = run.scene.geometry
    sp = run.seepage
    d = run.scene.particles.mean_diameter
    names = {f.name for f in dataclasses.fields(SeepageParams)}
    shared = {f.name: getattr(sp, f.name) for f in dataclasses.fields(sp) if f.name in names}
    shared["porosity_tol"] = sp.porosity_tol or None  # 0 in the config means off
    # Openings away from the crown, or several, go to the mesh by position; one crown
    # opening keeps the mesh it always had.
    openings = run.openings(case) if not case.crown_only else []
    if openings:
        openings[0] = (width, openings[0][1])
    narrowest = min([width] + [w for w, _ in openings])
    pc = run.scene.particles
    # A layered ground: each band's own mean grain diameter enters Kozeny-Carman.
    grain = tuple((z0, z1, (layer.r_min + layer.r_max) * pc.particle_scale)
                  for z0, z1, layer in pc.bands(g.height)) if pc.layers else ()
    return SeepageParams(
        **shared, width=g.width, height=g.height, gwl=case.gwl, xc=g.pipe_x, zc=g.pipe_z,
        rp=g.pipe_radius, defect_width=width, h_far=sp.cell_far_diameters * d,
        h_defect=min(sp.cell_defect_diameters * d, 0.5 * narrowest), d_p=d, grain_layers=grain,
        **({"defects": tuple(openings)} if openings else {}))


def load_profile(source=None) -> tuple[dict, RunConfig]:
    """The one profile loader of every entry point (the command line and the workflow).

    ``source`` is a YAML file, an already-parsed mapping (the workflow's ``config``) or
    None (every key its default). Every section is checked and every case's parameters,
    seepage model included, are built, so any bad value is refused here, naming the key,
    the value and what is allowed (``ConfigError``), before any work. Returns
    ``(raw mapping, RunConfig)``."""
    if source is None:
        raw = {}
    elif isinstance(source, dict):
        raw = source
    else:
        raw = load_yaml(source)
    return raw, RunConfig.from_dict(raw)
