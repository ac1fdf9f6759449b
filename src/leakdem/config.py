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
            raise ConfigError(f"{section}.{key}", value, f"one of the keys {sorted(names)}")
        if not _type_ok(value, hints[key]):
            raise ConfigError(f"{section}.{key}", value, f"a value of type {hints[key]}")
    kwargs = {k: (float(v) if hints[k] is float else v) for k, v in data.items()}
    if any(isinstance(v, list) for v in kwargs.values()):
        kwargs = {k: (tuple(v) if isinstance(v, list) else v) for k, v in kwargs.items()}
    return cls(**kwargs)


def _positive(key, value):
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(key, value, "a finite number > 0")


@dataclass(frozen=True)
class GeometryConfig:
    """The model box and the pipe (m): Figure 4 of the paper."""

    width: float = 8.0
    height: float = 4.0
    pipe_x: float = 4.0
    pipe_z: float = 1.0
    pipe_diameter: float = 1.0

    def __post_init__(self):
        for k in ("width", "height", "pipe_diameter"):
            _positive(f"geometry.{k}", getattr(self, k))
        rp = 0.5 * self.pipe_diameter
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


@dataclass(frozen=True)
class ParticleConfig:
    """Radii uniform in [r_min, r_max] x particle_scale (m); density (kg/m3)."""

    r_min: float = 0.006
    r_max: float = 0.009
    particle_scale: float = 1.0
    density: float = 1800.0

    def __post_init__(self):
        for k in ("r_min", "r_max", "particle_scale", "density"):
            _positive(f"particles.{k}", getattr(self, k))
        if self.r_min > self.r_max:
            raise ConfigError("particles.r_min", self.r_min, f"a radius <= particles.r_max = {self.r_max}")

    @property
    def radius_range(self) -> tuple[float, float]:
        return self.r_min * self.particle_scale, self.r_max * self.particle_scale

    @property
    def mean_diameter(self) -> float:
        return (self.r_min + self.r_max) * self.particle_scale


@dataclass(frozen=True)
class DemConfig:
    """Engine knobs: timestep safety factor (-), Verlet skin (fraction of mean radius)."""

    timestep_safety: float = 0.8
    skin_factor: float = 0.5
    threads: int = 0  # 0: numba's default

    def __post_init__(self):
        if not 0.0 < self.timestep_safety <= 1.0:
            raise ConfigError("dem.timestep_safety", self.timestep_safety, "a fraction in (0, 1]")
        _positive("dem.skin_factor", self.skin_factor)
        if self.threads < 0:
            raise ConfigError("dem.threads", self.threads, "0 (default) or a positive thread count")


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
        # Below hexagonal close packing (1 - pi / (2 sqrt 3) = 0.093) no disk packing of
        # this size range exists; above 0.3 a 2D bed is not stable under gravity.
        if not 0.0931 <= self.porosity <= 0.30:
            raise ConfigError("bed.porosity", self.porosity,
                              "a 2D porosity in [0.0931, 0.30] (hexagonal close packing to a loose stable bed)")
        if not 0.0 < self.porosity_tolerance < 0.1:
            raise ConfigError("bed.porosity_tolerance", self.porosity_tolerance, "a tolerance in (0, 0.1)")
        if not 0.0 <= self.local_damping < 1.0:
            raise ConfigError("bed.local_damping", self.local_damping, "a coefficient in [0, 1)")
        _positive("bed.ratio_tolerance", self.ratio_tolerance)
        if self.wall_friction < 0:
            raise ConfigError("bed.wall_friction", self.wall_friction, "a coefficient >= 0")
        for k in ("expansion_steps", "max_steps", "n_layers"):
            if getattr(self, k) < 1:
                raise ConfigError(f"bed.{k}", getattr(self, k), "an integer >= 1")
        _positive("bed.stress_cell", self.stress_cell)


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
