"""The sections every scene shares (geometry, particles and ground layers, contact, DEM,
bed, shear) and ``SceneConfig``, which holds them; the paper-style timestep that maps the
paper's PFC steps to seconds."""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..dem.model import ContactModel
from ..errors import ConfigError


from .limits import check_limits, section_from_dict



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


# The safety factor of the paper-style step that maps the paper's PFC steps to seconds.
# It is fixed, not dem.timestep_safety: making our step finer must not shorten the
# simulated time.
PAPER_TIMESTEP_SAFETY = 0.8


def paper_timestep(cfg: "SceneConfig") -> float:
    """The paper-style timestep (s): 0.8 x the PFC-style critical step of the paper's
    smallest disk (particle_scale 1), the mapping from PFC steps to seconds. The paper ran
    PFC's linear law, so the mapping keeps it whatever ``contact.law`` this run uses."""
    import dataclasses

    from ..dem import Particles, critical_timestep
    p = Particles.create([0.0], [0.0], [cfg.particles.r_min], cfg.particles.density)
    return PAPER_TIMESTEP_SAFETY * critical_timestep(p, dataclasses.replace(cfg.contact, law="linear"))
