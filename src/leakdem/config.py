"""Typed, validated configuration: one frozen dataclass per section.

A run's configuration is a nested mapping (YAML on disk). Each section is turned into its
dataclass by ``section_from_dict``, which rejects unknown keys and wrong types, naming
the key, the value and what is allowed. Physics code receives these objects, never a
raw mapping.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .dem.model import ContactModel
from .errors import ConfigError
from .seepage.coupling import FORCE_MODELS as _SEEPAGE_FORCE_MODELS
from .seepage.coupling import POROSITY_METHODS as _SEEPAGE_POROSITY_METHODS
from .seepage.coupling import SOLVERS as _SEEPAGE_SOLVERS
from .seepage.coupling import TOP_BOUNDARIES as _SEEPAGE_TOP_BOUNDARIES
from .seepage.flow_law import FLOW_LAWS as _SEEPAGE_FLOW_LAWS


def _type_ok(value, tp) -> bool:
    origin = typing.get_origin(tp)
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is bool:
        return isinstance(value, bool)
    if tp is str:
        return isinstance(value, str)
    if origin in (tuple, list):
        return isinstance(value, (list, tuple))
    if origin is typing.Union:
        return any(_type_ok(value, a) for a in typing.get_args(tp))
    if tp is type(None):
        return value is None
    return True


# Keys a later version removed, each with the value whose behaviour the code kept (None:
# the key acted only through a switch listed with its value). A config that sets one is
# refused with the reason; a results folder recorded with the kept behaviour is accepted
# as it is (``leakdem.profiles.settings_differences``).
RETIRED_KEYS = {"dem.sleep": False, "dem.sleep_displacement": None, "dem.sleep_force": None,
                "dem.sleep_dwell": None, "convergence.sleep_factor": None}
RETIRED_WHY = ("nothing: sleeping bodies were removed after revision 62e49f6 (they moved results beyond the "
               "noise and saved nothing; manual, The model, 'Sleeping bodies: removed'); delete the key")


def refuse_retired_keys(raw: dict) -> None:
    """Refuse any ``RETIRED_KEYS`` entry set in the raw config mapping, by name."""
    for key in RETIRED_KEYS:
        section, name = key.split(".", 1)
        block = (raw or {}).get(section)
        if isinstance(block, dict) and name in block:
            raise ConfigError(key, block[name], RETIRED_WHY)


def section_from_dict(cls, data, section: str):
    """Build dataclass ``cls`` from mapping ``data`` (missing keys take defaults)."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(section, data, "a mapping of keys to values")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in names:
            if f"{section}.{key}" in RETIRED_KEYS:
                raise ConfigError(f"{section}.{key}", value, RETIRED_WHY)
            raise ConfigError(f"{section}.{key}", value, f"one of the keys {sorted(names)}")
        if not _type_ok(value, hints[key]):
            raise ConfigError(f"{section}.{key}", value, f"a value of type {hints[key]}")
    kwargs = {k: (float(v) if hints[k] is float else v) for k, v in data.items()}
    if any(isinstance(v, list) for v in kwargs.values()):
        kwargs = {k: (tuple(v) if isinstance(v, list) else v) for k, v in kwargs.items()}
    return cls(**kwargs)


@dataclass(frozen=True)
class Limit:
    """The allowed range of one scalar key: ``low`` / ``high`` (None: open), each bound
    inclusive or strict; ``text`` says it in words (generated when empty)."""

    low: float | None = None
    high: float | None = None
    low_strict: bool = False
    high_strict: bool = False
    text: str = ""

    def ok(self, v) -> bool:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return False
        if self.low is not None and not (v > self.low if self.low_strict else v >= self.low):
            return False
        if self.high is not None and not (v < self.high if self.high_strict else v <= self.high):
            return False
        return True

    def describe(self) -> str:
        if self.text:
            return self.text
        if self.low is not None and self.high is not None:
            return (f"a number in {'(' if self.low_strict else '['}{self.low:g}, {self.high:g}"
                    f"{')' if self.high_strict else ']'}")
        if self.low is not None:
            return f"a finite number {'>' if self.low_strict else '>='} {self.low:g}"
        return f"a finite number {'<' if self.high_strict else '<='} {self.high:g}"

    def schema(self) -> dict:
        """The JSON-schema keywords of this range."""
        out = {}
        if self.low is not None:
            out["exclusiveMinimum" if self.low_strict else "minimum"] = self.low
        if self.high is not None:
            out["exclusiveMaximum" if self.high_strict else "maximum"] = self.high
        return out


def _gt(v, text=""):
    return Limit(low=v, low_strict=True, text=text)


def _ge(v, text=""):
    return Limit(low=v, text=text)


_INT1 = "an integer >= 1"

# The one table of every bounded scalar key's range. The dataclasses below check it
# (``check_limits``); the schema (workflow/schemas/config.schema.yaml) carries the same
# minimum / maximum keywords, and ``python -m leakdem.docs --check`` (run by the test
# suite) fails when the two disagree; the README's configuration table shows them.
# Cross-key rules (r_min <= r_max, n_min < n_max, the pipe inside the box, ...) stay in
# the dataclasses and in ``RunConfig.from_dict``.
LIMITS = {
    "geometry.width": _gt(0), "geometry.height": _gt(0), "geometry.pipe_diameter": _gt(0),
    "geometry.pipe_wall_thickness": _ge(0, "a thickness >= 0 m, below the pipe's outer radius"),
    "particles.r_min": _gt(0), "particles.r_max": _gt(0), "particles.particle_scale": _gt(0),
    "particles.density": _gt(0),
    "dem.timestep_safety": Limit(0.0, 1.0, low_strict=True, text="a fraction in (0, 1]"),
    "dem.skin_factor": _gt(0),
    "dem.threads": _ge(0, "0 (default) or a positive thread count"),
    # Below hexagonal close packing (1 - pi / (2 sqrt 3) = 0.093) no disk packing of this
    # size range exists; above 0.3 a 2D bed is not stable under gravity.
    "bed.porosity": Limit(0.0931, 0.30, text="a 2D porosity in [0.0931, 0.30] (hexagonal close packing "
                                             "to a loose stable bed)"),
    "bed.porosity_tolerance": Limit(0.0, 0.1, True, True, "a tolerance in (0, 0.1)"),
    "bed.local_damping": Limit(0.0, 1.0, high_strict=True, text="a coefficient in [0, 1)"),
    "bed.ratio_tolerance": _gt(0),
    "bed.wall_friction": _ge(0, "a coefficient >= 0"),
    "bed.expansion_steps": _ge(1, _INT1), "bed.max_steps": _ge(1, _INT1), "bed.n_layers": _ge(1, _INT1),
    "bed.stress_cell": _gt(0),
    "shear.shear_velocity": _gt(0, "a value > 0"), "shear.max_displacement": _gt(0, "a value > 0"),
    "shear.servo_alpha": _gt(0, "a value > 0"), "shear.servo_tolerance": _gt(0, "a value > 0"),
    "shear.shear_band_diameters": _gt(0, "a value > 0"),
    "calibration.target_deg": Limit(0.0, 90.0, True, True, "an angle in (0, 90) deg"),
    "calibration.tol_deg": _gt(0, "a tolerance > 0 deg"),
    "calibration.max_trials": _ge(1, _INT1),
    "leakage.duration": _ge(0, "seconds >= 0 (0: use paper_steps)"),
    "leakage.output_interval": _gt(0), "leakage.checkpoint_interval": _gt(0), "leakage.stress_cell": _gt(0),
    "leakage.stress_fine_cell": _gt(0),
    "leakage.time_exponent": _gt(0, "an exponent > 0"),
    "leakage.surface_bin_diameters": _gt(0), "leakage.settlement_threshold_diameters": _gt(0),
    "leakage.surge_rise": _gt(0), "leakage.jam_ratio": _gt(0),
    "leakage.min_opening_diameters": _ge(0, "a number of mean diameters >= 0 (0: off)"),
    "leakage.snapshots": _ge(4, "at least 4 snapshots"),
    "leakage.replicates": _ge(1, _INT1),
    "leakage.replicate_duration": _ge(0, "a duration >= 0 s (0: every realisation runs the whole leakage)"),
    "seepage.cell_far_diameters": _gt(0), "seepage.cell_defect_diameters": _gt(0),
    "seepage.refine_radius": _ge(0, "a distance >= 0 m"),
    "seepage.C0": _gt(0), "seepage.rho_w": _gt(0), "seepage.mu": _gt(0),
    "seepage.n_min": Limit(0.0, 1.0, True, True, "a porosity bound in (0, 1)"),
    "seepage.n_max": Limit(0.0, 1.0, True, True, "a porosity bound in (0, 1)"),
    "seepage.kernel_diameters": _gt(0),
    "seepage.coupling_interval": _ge(1, "an integer >= 1 step"),
    "seepage.porosity_tol": Limit(0.0, 1.0, high_strict=True, text="a porosity change in [0, 1) (0: off)"),
    "seepage.porosity_check_interval": _ge(1, "an integer >= 1 step"),
    "seepage.tolerance": Limit(0.0, 1e-4, low_strict=True, text="a relative residual in (0, 1e-4]"),
    "seepage.top_flux": _ge(0, "a Darcy flux >= 0 m/s into the domain (> 0 with top_boundary flux or "
                               "recharge, 0 with head)"),
    "seepage.ergun_tolerance": Limit(0.0, 1.0, True, True, "a relative change of K_eff in (0, 1)"),
    "seepage.ergun_max_iterations": _ge(1, _INT1),
    "sweep.replicates": _ge(1, _INT1),
    # A case's own key (schema: cases.<name>.defect_angle); +-180 deg are both the invert.
    "cases.defect_angle": Limit(-180.0, 180.0, text="an angle in [-180, 180] deg from the crown "
                                                    "(positive towards +x)"),
    # Checked by the study's own section (leakdem.report.convergence.ConvergenceConfig).
    "convergence.replicates": _ge(2, "an integer >= 2"),
    "convergence.tolerance": Limit(0.0, 1.0, True, True, "a fraction in (0, 1)"),
    "convergence.duration_fraction": Limit(0.0, 1.0, low_strict=True, text="a fraction in (0, 1]"),
    # Checked by the ladder's own section (leakdem.report.ladder.LadderConfig).
    "ladder.replicates": _ge(1, _INT1),
    "ladder.paper_duration": _gt(0, "paper seconds > 0"),
    "ladder.anchor_particle_scale": _gt(0, "a particle scale > 0"),
    "ladder.anchor_paper_duration": _gt(0, "paper seconds > 0"),
    "ladder.anchor_checkpoint_interval": _gt(0, "scaled seconds > 0"),
}

# The keys that take names, and the names they take (contact.dashpot_mode and
# contact.source are the contact model's own: ``leakdem.dem.model``).
CHOICES = {
    "leakage.time_scaling": ("none", "beverloo", "power"),
    # the seepage model's own names (leakdem.seepage.coupling), so the two cannot drift
    "seepage.porosity_method": _SEEPAGE_POROSITY_METHODS,
    "seepage.force_model": _SEEPAGE_FORCE_MODELS,
    "seepage.solver": _SEEPAGE_SOLVERS,
    "seepage.top_boundary": _SEEPAGE_TOP_BOUNDARIES,
    "seepage.law": _SEEPAGE_FLOW_LAWS,
}


def check_limits(section: str, obj) -> None:
    """Refuse any key of ``section`` outside its ``LIMITS`` range or ``CHOICES``, naming the
    key, the value and what is allowed."""
    prefix = section + "."
    for key, lim in LIMITS.items():
        if key.startswith(prefix):
            v = getattr(obj, key[len(prefix):])
            if not lim.ok(v):
                raise ConfigError(key, v, lim.describe())
    for key, names in CHOICES.items():
        if key.startswith(prefix):
            v = getattr(obj, key[len(prefix):])
            if v not in names:
                raise ConfigError(key, v, f"one of {sorted(names)}")



@dataclass(frozen=True)
class GeometryConfig:
    """The model box and the pipe (m): Figure 4 of the paper."""

    width: float = 8.0
    height: float = 4.0
    pipe_x: float = 4.0
    pipe_z: float = 1.0
    pipe_diameter: float = 1.0
    # 0: the pipe is a zero-thickness arc (sharp opening corners); t > 0: a wall of depth t.
    pipe_wall_thickness: float = 0.0

    def __post_init__(self):
        check_limits("geometry", self)
        rp = 0.5 * self.pipe_diameter
        if not 0.0 <= self.pipe_wall_thickness < rp:
            raise ConfigError("geometry.pipe_wall_thickness", self.pipe_wall_thickness,
                              f"a thickness in [0, {rp}) m (below the pipe's outer radius)")
        if not (rp < self.pipe_x < self.width - rp):
            raise ConfigError("geometry.pipe_x", self.pipe_x,
                              f"a centre at least a pipe radius ({rp} m) inside (0, {self.width}) m")
        if not (rp < self.pipe_z < self.height - rp):
            raise ConfigError("geometry.pipe_z", self.pipe_z,
                              f"a centre at least a pipe radius ({rp} m) inside (0, {self.height}) m")

    @property
    def pipe_radius(self) -> float:
        return 0.5 * self.pipe_diameter

    @property
    def crown(self) -> float:
        return self.pipe_z + self.pipe_radius


# The keys of one ground layer (particles.layers); a key a layer leaves out takes the
# particles section's value. ``contact`` overrides contact-section keys for the layer's
# grains (a material per layer); law and dashpot mode stay one per scene.
LAYER_KEYS = ("name", "top", "thickness", "r_min", "r_max", "density", "contact", "calibration_target_deg")
LAYER_CONTACT_KEYS = ("friction", "rolling_friction", "stiffness_ratio", "e_star", "normal_damping",
                      "shear_damping", "poisson_ratio", "source")


def _layer_contact(key, data) -> dict:
    """A layer's ``contact`` mapping, each value checked as the contact section checks it."""
    if not isinstance(data, dict):
        raise ConfigError(key, data, f"a mapping with keys from {list(LAYER_CONTACT_KEYS)}")
    for k, v in data.items():
        if k in ("law", "dashpot_mode"):
            raise ConfigError(f"{key}.{k}", v, f"no per-layer {k}: the kernels take one {k} for the whole "
                              f"ground; set contact.{k}")
        if k not in LAYER_CONTACT_KEYS:
            raise ConfigError(f"{key}.{k}", v, f"one of the layer contact keys {list(LAYER_CONTACT_KEYS)}")
        try:
            ContactModel(**{k: v})
        except ConfigError as exc:
            raise ConfigError(f"{key}.{k}", v, exc.allowed) from None
        except TypeError:
            raise ConfigError(f"{key}.{k}", v, "a number") from None
    return {k: (v if k == "source" else float(v)) for k, v in data.items()}


def _layer_from_dict(i, data, base) -> "GroundLayer":
    key = f"particles.layers[{i}]"
    if not isinstance(data, dict):
        raise ConfigError(key, data, f"a mapping with keys from {list(LAYER_KEYS)}")
    contact = {f.name for f in dataclasses.fields(ContactModel)}
    for k, v in data.items():
        if k in contact:
            raise ConfigError(f"{key}.{k}", v, f"a layer's contact parameter under {key}.contact "
                              f"({{contact: {{{k}: ...}}}}), keys {list(LAYER_CONTACT_KEYS)}")
        if k not in LAYER_KEYS:
            raise ConfigError(f"{key}.{k}", v, f"one of the layer keys {list(LAYER_KEYS)}")
    out = {"name": data.get("name", f"layer{i}")}
    if not isinstance(out["name"], str):
        raise ConfigError(f"{key}.name", out["name"], "a text label")
    for k in ("top", "thickness"):
        v = data.get(k)
        if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and math.isfinite(v) and v > 0):
            raise ConfigError(f"{key}.{k}", v, "a length > 0 m (or leave it out)")
        out[k] = None if v is None else float(v)
    if out["top"] is not None and out["thickness"] is not None:
        raise ConfigError(f"{key}.thickness", out["thickness"],
                          "either top or thickness, not both (top is the layer's top elevation, m)")
    for k in ("r_min", "r_max", "density"):
        v = data.get(k, getattr(base, k))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > 0:
            raise ConfigError(f"{key}.{k}", v, "a value > 0 (" + ("kg/m3" if k == "density" else "m, at the "
                              "paper's scale, times particles.particle_scale") + ")")
        out[k] = float(v)
    if out["r_min"] > out["r_max"]:
        raise ConfigError(f"{key}.r_min", out["r_min"], f"a radius <= the layer's r_max = {out['r_max']}")
    out["contact"] = _layer_contact(f"{key}.contact", data.get("contact") or {})
    target = data.get("calibration_target_deg")
    if target is not None:
        if isinstance(target, bool) or not isinstance(target, (int, float)) or not 0.0 < target < 90.0:
            raise ConfigError(f"{key}.calibration_target_deg", target,
                              "a direct-shear friction angle in (0, 90) deg (or leave it out: calibration.target_deg)")
        if not out["contact"] or out["contact"].get("source") == "table2":
            raise ConfigError(f"{key}.calibration_target_deg", target,
                              f"a target only for a layer calibrated on its own: give the layer a contact: "
                              f"mapping whose source is calibrated ({key}.contact)")
        out["calibration_target_deg"] = float(target)
    return GroundLayer(**out)


@dataclass(frozen=True)
class GroundLayer:
    """One horizontal layer of the ground: its top elevation or thickness (m; the last
    layer may give neither and reach the surface), radii at the paper's scale (m, times
    particles.particle_scale) and solid density (kg/m3); contact: the contact-section keys
    this layer's grains override (empty: the contact section's material)."""

    name: str = ""
    top: float | None = None
    thickness: float | None = None
    r_min: float = 0.006
    r_max: float = 0.009
    density: float = 1800.0
    contact: dict = field(default_factory=dict)
    # The friction angle (deg) this layer's own calibration aims at; None: calibration.target_deg.
    calibration_target_deg: float | None = None


@dataclass(frozen=True)
class ParticleConfig:
    """Radii uniform in [r_min, r_max] x particle_scale (m); density (kg/m3).

    layers : a layered ground, listed from the bottom up (``GroundLayer``; empty:
    uniform ground of the section's radii and density). The section's r_min / r_max
    stay the reference size of the engine's lengths (mesh cells, skin, margins)."""

    r_min: float = 0.006
    r_max: float = 0.009
    particle_scale: float = 1.0
    density: float = 1800.0
    layers: tuple = ()

    def __post_init__(self):
        check_limits("particles", self)
        if self.r_min > self.r_max:
            raise ConfigError("particles.r_min", self.r_min, f"a radius <= particles.r_max = {self.r_max}")
        if not isinstance(self.layers, (list, tuple)):
            raise ConfigError("particles.layers", self.layers, "a list of layers from the bottom up")
        object.__setattr__(self, "layers", tuple(
            layer if isinstance(layer, GroundLayer) else
            _layer_from_dict(i, layer, self) for i, layer in enumerate(self.layers)))

    def bands(self, height: float) -> tuple:
        """``((z_bottom, z_top, layer), ...)`` of the layers from the bottom up (m),
        checked to tile ``[0, height]``: no overlap, no gap, the last reaching the
        surface. A uniform ground is one band of the section's own values."""
        if not self.layers:
            return ((0.0, float(height), GroundLayer("uniform", None, None, self.r_min, self.r_max,
                                                     self.density)),)
        out, z = [], 0.0
        for i, layer in enumerate(self.layers):
            last = i == len(self.layers) - 1
            if layer.top is not None:
                top = layer.top
            elif layer.thickness is not None:
                top = z + layer.thickness
            elif last:
                top = float(height)
            else:
                raise ConfigError(f"particles.layers[{i}].top", None,
                                  "a top elevation or a thickness (m): only the last layer may give "
                                  "neither and reach the surface")
            if not top > z:
                raise ConfigError(f"particles.layers[{i}].top", top,
                                  f"a top above the layer below's ({z:g} m): the layers overlap")
            if top > height + 1e-9 * height:
                raise ConfigError(f"particles.layers[{i}].top", top,
                                  f"a top within the box (<= geometry.height = {height:g} m)")
            d = (layer.r_min + layer.r_max) * self.particle_scale
            if top - z < 3.0 * d:  # a band thinner than a few grains is no layer
                raise ConfigError(f"particles.layers[{i}].{'top' if layer.top is not None else 'thickness'}",
                                  top if layer.top is not None else top - z,
                                  f"a layer at least 3 of its mean diameters ({3.0 * d:.3g} m) thick")
            out.append((z, float(top), layer))
            z = float(top)
        if abs(z - height) > 1e-9 * height:
            raise ConfigError(f"particles.layers[{len(self.layers) - 1}].top", z,
                              f"layers covering the box up to its surface, geometry.height = {height:g} m "
                              f"(or leave the last layer's top and thickness out)")
        out[-1] = (out[-1][0], float(height), out[-1][2])
        return tuple(out)

    @property
    def radius_range(self) -> tuple[float, float]:
        return self.r_min * self.particle_scale, self.r_max * self.particle_scale

    @property
    def mean_diameter(self) -> float:
        return (self.r_min + self.r_max) * self.particle_scale


@dataclass(frozen=True)
class DemConfig:
    """Engine knobs: timestep safety factor (-), Verlet skin (fraction of mean radius),
    numba threads."""

    timestep_safety: float = 0.8
    skin_factor: float = 0.5
    threads: int = 0  # 0: numba's default

    def __post_init__(self):
        check_limits("dem", self)


@dataclass(frozen=True)
class BedConfig:
    """Bed generation (Sec. 2, Figure 4).

    porosity : target 2D porosity in the interior (-); porosity_tolerance : accepted
    deviation; local_damping : PFC local damping during generation; ratio_tolerance :
    mean unbalanced-force ratio that counts as equilibrium; wall_friction : friction of
    the box walls (0: smooth walls, so no weight hangs on them); fill_margin : extra fill
    height above the surface, in mean diameters, removed by levelling; expansion_steps :
    steps over which radii grow to full size; max_steps : cap on every equilibration
    phase; max_mean_overlap : mean overlap / radius beyond which the compacted packing
    counts as jammed short of the target; interior_margin : distance from walls and pipe, in mean diameters, of the
    region where porosity is measured; n_layers : colour layers for pictures.
    """

    porosity: float = 0.16
    porosity_tolerance: float = 0.005
    local_damping: float = 0.7
    ratio_tolerance: float = 1e-4
    wall_friction: float = 0.0
    fill_margin: float = 4.0
    expansion_steps: int = 20000
    max_steps: int = 400000
    interior_margin: float = 5.0
    n_layers: int = 8
    stress_cell: float = 0.25
    max_mean_overlap: float = 0.02
    seed: int = 1

    def __post_init__(self):
        check_limits("bed", self)



@dataclass(frozen=True)
class ShearConfig:
    """Direct-shear settings (paper Figure 5, claim C1; the scene is ``scenes.shear``).

    normal_stresses : Pa; length_diameters, height_diameters : box size in mean
    diameters; shear_velocity : m/s of the upper half; max_displacement : shear
    displacement as a fraction of the box length; servo_alpha : PFC servo relaxation
    factor (-); servo_tolerance : normal stress held within this fraction; record_every :
    steps between samples; consolidation_steps : cap on consolidation; rate_check : also
    shear the middle normal stress at half the velocity; shear_band_diameters : shear
    zone thickness (mean diameters) used for the inertial number.
    """

    normal_stresses: tuple = (50e3, 100e3, 150e3, 200e3)
    length_diameters: float = 40.0
    height_diameters: float = 20.0
    shear_velocity: float = 0.02
    max_displacement: float = 0.12
    servo_alpha: float = 0.5
    servo_tolerance: float = 0.02
    record_every: int = 200
    consolidation_steps: int = 200000
    rate_check: bool = True
    shear_band_diameters: float = 10.0

    def __post_init__(self):
        s = self.normal_stresses
        if not isinstance(s, (tuple, list)) or len(s) == 0:
            raise ConfigError("shear.normal_stresses", s, "a non-empty list of normal stresses (Pa)")
        for v in s:
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
                raise ConfigError("shear.normal_stresses", list(s), "normal stresses > 0 Pa")
        if len(s) < 2:
            raise ConfigError("shear.normal_stresses", list(s), "at least two stresses for a Mohr-Coulomb fit")
        if self.length_diameters < 10 or self.height_diameters < 6:
            raise ConfigError("shear.length_diameters", (self.length_diameters, self.height_diameters),
                              "a box of at least 10 x 6 mean diameters")
        check_limits("shear", self)

    @classmethod
    def from_dict(cls, data):
        obj = section_from_dict(cls, data, "shear")
        return dataclasses.replace(obj, normal_stresses=tuple(float(v) for v in obj.normal_stresses))


def contact_from_dict(data) -> ContactModel:
    return section_from_dict(ContactModel, data, "contact")


def load_yaml(path) -> dict:
    path = Path(path)
    if not path.exists():
        raise ConfigError("config", str(path), "an existing YAML file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError("config", str(path), f"valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError("config", str(path), "a YAML mapping at the top level")
    return data


@dataclass(frozen=True)
class SceneConfig:
    """The sections shared by every scene."""

    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    particles: ParticleConfig = field(default_factory=ParticleConfig)
    contact: ContactModel = field(default_factory=ContactModel)
    dem: DemConfig = field(default_factory=DemConfig)
    bed: BedConfig = field(default_factory=BedConfig)

    def __post_init__(self):
        self.particles.bands(self.geometry.height)  # the layers tile the box
        for i, layer in enumerate(self.particles.layers):
            # A layer's own material (law and dashpot mode were refused in the layer).
            if layer.contact:
                try:
                    dataclasses.replace(self.contact, **layer.contact)
                except ConfigError as exc:
                    raise ConfigError(f"particles.layers[{i}].{exc.key}", exc.value, exc.allowed) from None
            if (layer.calibration_target_deg is not None
                    and layer.contact.get("source", self.contact.source) != "calibrated"):
                raise ConfigError(f"particles.layers[{i}].calibration_target_deg", layer.calibration_target_deg,
                                  "a target only for a layer calibrated on its own (its contact source, "
                                  f"here contact.source = {self.contact.source!r}, is not calibrated)")

    @classmethod
    def from_dict(cls, data: dict) -> "SceneConfig":
        data = dict(data or {})
        return cls(
            geometry=section_from_dict(GeometryConfig, data.get("geometry"), "geometry"),
            particles=section_from_dict(ParticleConfig, data.get("particles"), "particles"),
            contact=contact_from_dict(data.get("contact")),
            dem=section_from_dict(DemConfig, data.get("dem"), "dem"),
            bed=section_from_dict(BedConfig, data.get("bed"), "bed"),
        )

    def to_dict(self) -> dict:
        return {name: dataclasses.asdict(getattr(self, name)) for name in
                ("geometry", "particles", "contact", "dem", "bed")}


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
        from .naming import sweep_case_name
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
            from .seepage.layers import check_layers
            try:
                check_layers(self.k_layers)
            except (ValueError, TypeError) as exc:
                raise ConfigError("seepage.k_layers", list(self.k_layers),
                                  f"[z_bottom, z_top, multiplier] triples ({exc})") from None


# The safety factor of the paper-style step that maps the paper's PFC steps to seconds.
# It is fixed, not dem.timestep_safety: making our step finer must not shorten the
# simulated time.
PAPER_TIMESTEP_SAFETY = 0.8


def paper_timestep(cfg: "SceneConfig") -> float:
    """The paper-style timestep (s): 0.8 x the PFC-style critical step of the paper's
    smallest disk (particle_scale 1), the mapping from PFC steps to seconds. The paper ran
    PFC's linear law, so the mapping keeps it whatever ``contact.law`` this run uses."""
    import dataclasses

    from .dem import Particles, critical_timestep
    p = Particles.create([0.0], [0.0], [cfg.particles.r_min], cfg.particles.density)
    return PAPER_TIMESTEP_SAFETY * critical_timestep(p, dataclasses.replace(cfg.contact, law="linear"))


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
        from .defects import solid_arcs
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
        from .seepage.coupling import SeepageParamError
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
    from .seepage.coupling import SeepageParams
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
