"""Typed inputs of the DEM: the contact model, the particles and the walls.

The contact model is a frozen, validated dataclass whose keywords are resolved once,
before any run, to what the kernels use: a law code and a row of coefficients
(``ContactModel.law_code``, ``ContactModel.coefficients()``). ``Materials`` holds one
contact model per material and builds the kernels' table of rows per material pair,
mixing different materials by a rule of ``MIXING``. ``LAWS`` is the table of
contact laws: one row per law, naming its kernel's code, the keys it reads, the overlap
its critical-step credit assumes and its analytic restitution. Particles and walls are
structs of arrays (SI units, plane strain, unit thickness t = 1 m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import ConfigError
from . import geometry
from . import law as laws

THICKNESS = 1.0  # m: a disk is a cylinder of unit length (plane strain)

DASHPOT_MODES = {
    "full": laws.DASHPOT_FULL,
    "no_tension": laws.DASHPOT_NO_TENSION,
    "slip_off": laws.DASHPOT_SLIP_OFF,
    "no_tension_slip_off": laws.DASHPOT_NO_TENSION_SLIP_OFF,
}


# Where the contact micro-parameters come from (see ContactModel.source).
CONTACT_SOURCES = ("calibrated", "table2")


def _linear_restitution(beta: float) -> float:
    """Linear spring-dashpot: ``e = exp(-pi b / sqrt(1 - b^2))``."""
    return math.exp(-math.pi * beta / math.sqrt(1.0 - beta * beta))


def _hertz_restitution(beta: float) -> float:
    """Hertz spring with the dashpot ``2 beta sqrt(m_c kn)`` on the tangent stiffness
    ``kn = 3/2 k delta^(1/2)``: ``m x'' + sqrt(6) beta sqrt(m k) x^(1/4) x' + k x^(3/2) = 0``,
    whose restitution is exactly the linear one at the damping ratio ``sqrt(6/5) beta``
    (Antypov & Elliott, EPL 94 (2011) 50004; Feng, arXiv:2603.27764 (2026): a Hertz
    spring with damping ``alpha sqrt(m k) x^(1/4)`` restitutes like a linear one of ratio
    ``alpha / sqrt(5)``); 0 when that ratio reaches 1 (overdamped)."""
    z = math.sqrt(1.2) * beta
    return _linear_restitution(z) if z < 1.0 else 0.0


@dataclass(frozen=True)
class Law:
    """One row of the contact-law table.

    code : the kernel's law code (``laws.LINEAR``, ...); uses : the contact keys its
    stiffness reads; reference_overlap : overlap / radius of the contacts the critical
    step credits every body with (0 where the stiffness does not depend on the overlap);
    restitution : the normal restitution of its dashpot as a function of
    ``normal_damping`` (analytic, no gravity).
    """

    code: int
    uses: tuple
    reference_overlap: float
    restitution: Callable[[float], float]


LAWS = {
    # PFC linear + rrlinear (the paper's).
    "linear": Law(laws.LINEAR, ("e_star", "stiffness_ratio"), 0.0, _linear_restitution),
    # Hertz normal, Mindlin shear, same rolling resistance and dashpots. Its step credit:
    # contacts overlapping by 2 % of the radius (bed.max_mean_overlap's default); the
    # step scales as overlap^(-1/4), so a contact at 16 x that overlap halves it.
    "hertz_mindlin": Law(laws.HERTZ_MINDLIN, ("e_star", "poisson_ratio"), 0.02, _hertz_restitution),
}


def _check_range(key, value, lo, hi, lo_open=False, hi_open=False):
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ConfigError(key, value, f"a finite number in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}")
    bad_lo = value <= lo if lo_open else value < lo
    bad_hi = value >= hi if hi_open else value > hi
    if bad_lo or bad_hi:
        raise ConfigError(key, value, f"a number in {'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}")


@dataclass(frozen=True)
class ContactModel:
    """The contact model: a law from ``LAWS`` and its coefficients (paper Table 2 defaults).

    Attributes
    ----------
    e_star : float
        Effective modulus E* (Pa). ``linear``: ``kn = A E* / L``; ``hertz_mindlin``:
        ``Fn = 4/3 E* sqrt(R*) delta^(3/2)``, E* = E / (2 (1 - nu^2)) for like grains.
    stiffness_ratio : float
        ``kn / ks`` (-) of the ``linear`` law.
    friction : float
        Sliding friction coefficient mu (-).
    rolling_friction : float
        Rolling resistance coefficient mu_r (-).
    normal_damping, shear_damping : float
        Critical damping ratios beta_n, beta_s of the contact dashpots (-).
    dashpot_mode : str
        PFC ``dp_mode``: ``full`` (0, PFC's default), ``no_tension`` (1), ``slip_off`` (2),
        ``no_tension_slip_off`` (3).
    source : str
        Where the micro-parameters friction, rolling_friction and stiffness_ratio come
        from: ``calibrated`` (default: the direct-shear calibration's artefact, the values
        here being the search's start) or ``table2`` (the paper's Table 2 as published,
        i.e. this section as written). The engine itself ignores it.
    law : str
        The contact law, a key of ``LAWS``: ``linear`` (PFC linear + rrlinear, the
        paper's) or ``hertz_mindlin``.
    poisson_ratio : float
        Poisson's ratio nu of the grains (-), read by ``hertz_mindlin`` only (Mindlin's
        ``ks / kn = 2 (1 - nu) / (2 - nu)``).
    """

    e_star: float = 5.0e7
    stiffness_ratio: float = 2.0
    friction: float = 0.3
    rolling_friction: float = 0.3
    normal_damping: float = 0.2
    shear_damping: float = 0.2
    dashpot_mode: str = "full"
    source: str = "calibrated"
    law: str = "linear"
    poisson_ratio: float = 0.25

    def __post_init__(self):
        if self.law not in LAWS:
            raise ConfigError("contact.law", self.law, f"one of {list(LAWS)}")
        _check_range("contact.e_star", self.e_star, 0.0, math.inf, lo_open=True, hi_open=True)
        _check_range("contact.stiffness_ratio", self.stiffness_ratio, 0.0, math.inf, lo_open=True, hi_open=True)
        _check_range("contact.friction", self.friction, 0.0, math.inf, hi_open=True)
        _check_range("contact.rolling_friction", self.rolling_friction, 0.0, math.inf, hi_open=True)
        _check_range("contact.normal_damping", self.normal_damping, 0.0, 1.0, hi_open=True)
        _check_range("contact.shear_damping", self.shear_damping, 0.0, 1.0, hi_open=True)
        _check_range("contact.poisson_ratio", self.poisson_ratio, 0.0, 0.5, hi_open=True)
        if self.dashpot_mode not in DASHPOT_MODES:
            raise ConfigError("contact.dashpot_mode", self.dashpot_mode, f"one of {sorted(DASHPOT_MODES)}")
        if self.source not in CONTACT_SOURCES:
            raise ConfigError("contact.source", self.source, f"one of {list(CONTACT_SOURCES)}")

    @property
    def dashpot_code(self) -> int:
        return DASHPOT_MODES[self.dashpot_mode]

    @property
    def law_code(self) -> int:
        """The kernels' code of this model's law."""
        return LAWS[self.law].code

    def coefficients(self) -> np.ndarray:
        """The kernels' coefficient row (slots ``laws.C_*``), built here and only here."""
        c = np.zeros(laws.N_COEF)
        c[laws.C_E_STAR] = self.e_star
        c[laws.C_KAPPA] = self.stiffness_ratio
        c[laws.C_BETA_N] = self.normal_damping
        c[laws.C_BETA_S] = self.shear_damping
        c[laws.C_MU] = self.friction
        c[laws.C_MU_R] = self.rolling_friction
        c[laws.C_DASHPOT] = self.dashpot_code
        nu = self.poisson_ratio
        c[laws.C_MINDLIN] = 2.0 * (1.0 - nu) / (2.0 - nu)
        c[laws.C_REF_OVERLAP] = LAWS[self.law].reference_overlap
        return c

    @property
    def restitution(self) -> float:
        """Normal restitution of this law's spring-dashpot at ``normal_damping`` (analytic)."""
        return LAWS[self.law].restitution(self.normal_damping)

    @property
    def reference_overlap(self) -> float:
        """Overlap / radius of the contacts the critical step credits every body with."""
        return LAWS[self.law].reference_overlap

    def stiffness(self, kind: int, ra, rb=None, overlap=None):
        """Tangent ``(kn, ks, kr)`` arrays (N/m, N/m, N m/rad) of contacts of ``kind``
        (``laws.PAIR``, ``laws.WALL``, ``laws.EQUAL``) between disks of radii ``ra``, ``rb``
        at ``overlap`` (m; default: the reference overlap x ``ra``), from the kernels'
        own law function."""
        ra = np.atleast_1d(np.asarray(ra, float))
        rb = ra if rb is None else np.broadcast_to(np.asarray(rb, float), ra.shape)
        if overlap is None:
            overlap = self.reference_overlap * ra
        ov = np.broadcast_to(np.asarray(overlap, float), ra.shape)
        ones = np.ones(ra.shape)
        _, kn, ks, kr = laws.stiffness(self.law_code, self.coefficients()[None, :],
                                      np.zeros(ra.shape, np.int64), kind,
                                      np.ascontiguousarray(ra), np.ascontiguousarray(rb), ones, ones,
                                      np.ascontiguousarray(ov))
        return kn, ks, kr

    def elastic_force(self, kind: int, ra, rb=None, overlap=0.0):
        """Elastic normal force (N per metre of thickness) at ``overlap`` (m)."""
        ra = np.atleast_1d(np.asarray(ra, float))
        rb = ra if rb is None else np.broadcast_to(np.asarray(rb, float), ra.shape)
        ov = np.broadcast_to(np.asarray(overlap, float), ra.shape)
        ones = np.ones(ra.shape)
        fn, _, _, _ = laws.stiffness(self.law_code, self.coefficients()[None, :], np.zeros(ra.shape, np.int64),
                                    kind, np.ascontiguousarray(ra),
                                    np.ascontiguousarray(rb), ones, ones, np.ascontiguousarray(ov))
        return fn

    def wall_overlap(self, radius: float, force: float) -> float:
        """Overlap (m) at which a disk of ``radius`` (m) pressed on a wall with ``force``
        (N per metre) is in equilibrium: the root of the law's own (monotone) elastic force."""
        lo, hi = 0.0, float(radius)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.elastic_force(laws.WALL, radius, overlap=mid)[0] < force:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-13 * radius:
                break
        return 0.5 * (lo + hi)

    def wall_normal_stiffness(self, radius: float, force: float | None = None) -> float:
        """Tangent normal stiffness (N/m) of a ball-wall contact of a disk of ``radius``
        (m) pressed with ``force`` (N per metre; None: at the reference overlap). The
        linear law's is ``2 E*`` whatever the load."""
        ov = self.reference_overlap * radius if force is None else self.wall_overlap(radius, force)
        return float(self.stiffness(laws.WALL, radius, overlap=ov)[0][0])


def _mean(x: float, y: float) -> float:
    """Geometric mean; exactly ``x`` for equal values (a material with itself)."""
    return x if x == y else math.sqrt(x * y)


def mix_lammps(a: ContactModel, b: ContactModel) -> ContactModel:
    """The contact of two different materials, as LAMMPS ``pair_style granular`` mixes
    the coefficients of types i and j when no ``pair_coeff i j`` is given (LAMMPS manual,
    pair_granular, "Mixing"): the geometric mean of every coefficient (friction, rolling
    friction, damping ratios, kn/ks, Poisson's ratio), except the modulus of a Hertz law,
    mixed as ``hertz/material``'s ``E_eff = ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j)^-1``,
    i.e. with ``E*_i = E_i / (2 (1 - nu_i^2))`` the harmonic form
    ``E*_ij = 2 / (1/E*_i + 1/E*_j)``. The linear law's E* (``kn = A E* / L``) mixes like
    LAMMPS ``hooke``'s kn, geometrically. Law and dashpot mode are not mixed: they must
    agree (``Materials``)."""
    if a == b:
        return a
    if a.law == "hertz_mindlin" and a.e_star != b.e_star:
        e_star = 2.0 / (1.0 / a.e_star + 1.0 / b.e_star)
    else:
        e_star = _mean(a.e_star, b.e_star)
    return ContactModel(
        e_star=e_star, stiffness_ratio=_mean(a.stiffness_ratio, b.stiffness_ratio),
        friction=_mean(a.friction, b.friction), rolling_friction=_mean(a.rolling_friction, b.rolling_friction),
        normal_damping=_mean(a.normal_damping, b.normal_damping),
        shear_damping=_mean(a.shear_damping, b.shear_damping), dashpot_mode=a.dashpot_mode,
        source=a.source, law=a.law, poisson_ratio=_mean(a.poisson_ratio, b.poisson_ratio))


# Mixing rules: the contact model of a pair of different materials (swappable by name).
MIXING = {"lammps": mix_lammps}


@dataclass(frozen=True)
class Materials:
    """A contact model per material (``Particles.material`` indexes ``models``) and per
    ordered pair of materials: ``interfaces`` ``{(i, j): ContactModel}`` where given (the
    pair's own calibration, PFC's contact model assignment per group pair), else the
    ``mixing`` rule of ``MIXING``. One law and one dashpot mode for all (the kernels take
    one law code per scene). ``table()`` is the kernels' coefficient table."""

    models: tuple
    interfaces: dict = field(default_factory=dict)
    mixing: str = "lammps"

    def __post_init__(self):
        models = tuple(self.models)
        if not models or not all(isinstance(m, ContactModel) for m in models):
            raise ConfigError("materials", self.models, "a non-empty list of ContactModel")
        object.__setattr__(self, "models", models)
        if self.mixing not in MIXING:
            raise ConfigError("materials.mixing", self.mixing, f"one of {sorted(MIXING)}")
        inter = {}
        for key, m in dict(self.interfaces).items():
            i, j = key
            if not (0 <= i < len(models) and 0 <= j < len(models) and i != j) or not isinstance(m, ContactModel):
                raise ConfigError("materials.interfaces", key, f"a pair of two different materials in [0, {len(models)}) "
                                  "mapped to a ContactModel")
            if inter.get((j, i), m) != m:
                raise ConfigError("materials.interfaces", key, "one model per pair (i, j) and (j, i)")
            inter[(i, j)] = inter[(j, i)] = m
        object.__setattr__(self, "interfaces", inter)
        for k, m in [(f"materials[{i}]", m) for i, m in enumerate(models)] + \
                [(f"materials.interfaces[{i}, {j}]", m) for (i, j), m in inter.items()]:
            for attr in ("law", "dashpot_mode"):
                if getattr(m, attr) != getattr(models[0], attr):
                    raise ConfigError(f"{k}.{attr}", getattr(m, attr),
                                      f"{getattr(models[0], attr)!r}, material 0's: one {attr} for every material")
        n = len(models)
        table = np.empty((n * n, laws.N_COEF))
        for i in range(n):
            for j in range(n):
                table[i * n + j] = self.pair(i, j).coefficients()
        object.__setattr__(self, "_table", table)

    @classmethod
    def of(cls, model) -> "Materials":
        """``model`` if it is a ``Materials``, else the one material ``model``."""
        return model if isinstance(model, Materials) else cls((model,))

    @property
    def n(self) -> int:
        return len(self.models)

    def pair(self, i: int, j: int) -> ContactModel:
        """The contact model of a contact between materials ``i`` and ``j``."""
        if i == j:
            return self.models[i]
        m = self.interfaces.get((i, j))
        return m if m is not None else MIXING[self.mixing](self.models[i], self.models[j])

    @property
    def law_code(self) -> int:
        return self.models[0].law_code

    def table(self) -> np.ndarray:
        """The kernels' coefficient table: row ``i n + j`` is ``pair(i, j).coefficients()``."""
        return self._table

    def stiffness(self, kind: int, ra, rb=None, overlap=None, mat_a=0, mat_b=None):
        """``ContactModel.stiffness`` of contacts between materials ``mat_a`` and ``mat_b``
        (scalars or arrays like ``ra``; walls and equal neighbours: ``mat_b = mat_a``)."""
        ra = np.atleast_1d(np.asarray(ra, float))
        rb = ra if rb is None else np.broadcast_to(np.asarray(rb, float), ra.shape)
        if overlap is None:
            overlap = self.models[0].reference_overlap * ra
        ov = np.broadcast_to(np.asarray(overlap, float), ra.shape)
        ma = np.broadcast_to(np.asarray(mat_a, np.int64), ra.shape)
        mb = ma if mat_b is None else np.broadcast_to(np.asarray(mat_b, np.int64), ra.shape)
        rows = np.ascontiguousarray(ma * self.n + mb) if self.n > 1 else np.zeros(ra.shape, np.int64)
        ones = np.ones(ra.shape)
        _, kn, ks, kr = laws.stiffness(self.law_code, self._table, rows, kind, np.ascontiguousarray(ra),
                                      np.ascontiguousarray(rb), ones, ones, np.ascontiguousarray(ov))
        return kn, ks, kr

    def wall_normal_stiffness(self, radius: float, force: float | None = None) -> float:
        """The stiffest material's ``ContactModel.wall_normal_stiffness`` (N/m)."""
        return max(m.wall_normal_stiffness(radius, force) for m in self.models)


def _motion(n, fixed, vx, vz, w) -> np.ndarray:
    motion = np.zeros(n, np.int8)
    if fixed is None:
        return motion
    fixed = np.asarray(fixed, bool)
    if fixed.shape != (n,):
        raise ConfigError("particles.fixed", f"shape {fixed.shape}", f"a mask of {n} booleans")
    for name, v in (("vx", vx), ("vz", vz), ("w", w)):
        if v is not None and np.any(np.asarray(v, float)[fixed] != 0.0):
            raise ConfigError(f"particles.{name}", "non-zero on a fixed particle", "zero: a fixed body does not move")
    motion[fixed] = 2  # kernels.FIXED
    return motion


def _material(n, material) -> np.ndarray:
    if material is None:
        return np.zeros(n, np.int16)
    mat = np.asarray(material)
    if mat.shape != (n,) or mat.dtype.kind not in "iu" or (n and (mat.min() < 0 or mat.max() > 32767)):
        raise ConfigError("particles.material", f"shape {mat.shape}, dtype {mat.dtype}",
                          f"{n} material indices (integers in [0, 32767])")
    return mat.astype(np.int16)


def disk_mass(r: np.ndarray, density: float) -> np.ndarray:
    """Mass (kg) of disks of radius ``r`` (m): ``rho pi R^2 t``."""
    return density * np.pi * np.asarray(r, float) ** 2 * THICKNESS


@dataclass
class Particles:
    """Per-particle arrays, length N, reordered together at every neighbour rebuild.

    x, z : centre (m); vx, vz : velocity (m/s); w : angular velocity (rad/s, ccw);
    r : radius (m); m : mass (kg); inertia : moment of inertia m R^2 / 2 (kg m^2);
    ids : persistent identity (int64); alive : bool; ext_fx, ext_fz : external force
    (N, e.g. seepage); x0, z0 : reference position for displacements (m);
    layer : the ground layer of a layered bed (particles.layers, 0 = bottom), else a
    colour band for pictures; motion : ``kernels.AWAKE`` or ``FIXED`` (a fixed
    body is never integrated). The remaining arrays are engine work space:
    fx, fz, tq : last unbalanced force (N) and torque (N m); xref, zref : positions at the last rebuild; removed_step : step of
    removal (>0 eroded into the pipe, <0 left the domain); status : instability code;
    material : index of the body's contact material (``Materials``, default 0).
    """

    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    w: np.ndarray
    r: np.ndarray
    m: np.ndarray
    inertia: np.ndarray
    ids: np.ndarray
    alive: np.ndarray
    ext_fx: np.ndarray
    ext_fz: np.ndarray
    x0: np.ndarray
    z0: np.ndarray
    layer: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    tq: np.ndarray
    xref: np.ndarray
    zref: np.ndarray
    removed_step: np.ndarray
    status: np.ndarray
    motion: np.ndarray
    material: np.ndarray

    FIELDS = ("x", "z", "vx", "vz", "w", "r", "m", "inertia", "ids", "alive", "ext_fx",
              "ext_fz", "x0", "z0", "layer", "fx", "fz", "tq", "xref", "zref",
              "removed_step", "status", "motion", "material")
    # Fields a state written before still bodies existed lacks: (dtype, fill value).
    # (Files written while sleeping bodies existed also hold their calm counters and
    # remembered forces, calm ... tq_sleep: ignored.)
    LATER_FIELDS = {"motion": (np.int8, 0),
                    # and before per-material contacts: every body is material 0
                    "material": (np.int16, 0)}

    @classmethod
    def create(cls, x, z, r, density, vx=None, vz=None, w=None, ids=None, layer=None, fixed=None,
               material=None):
        """Disks of radius ``r`` (m) and ``density`` (kg/m^3); ``fixed`` (bool mask) marks
        bodies that are never integrated (their velocity is zero); ``material`` (ints
        >= 0, default 0) indexes the scene's ``Materials``."""
        x = np.ascontiguousarray(x, float)
        z = np.ascontiguousarray(z, float)
        r = np.ascontiguousarray(r, float)
        n = x.shape[0]
        if z.shape != (n,) or r.shape != (n,):
            raise ConfigError("particles", f"shapes x{x.shape} z{z.shape} r{r.shape}", "three arrays of equal length")
        if n and (not np.all(np.isfinite(r)) or r.min() <= 0.0):
            raise ConfigError("particles.radius", float(np.nanmin(r)), "radii > 0")
        _check_range("particles.density", density, 0.0, math.inf, lo_open=True, hi_open=True)
        m = disk_mass(r, density)
        zeros = lambda: np.zeros(n)  # noqa: E731
        return cls(
            x=x.copy(), z=z.copy(),
            vx=zeros() if vx is None else np.array(vx, float),
            vz=zeros() if vz is None else np.array(vz, float),
            w=zeros() if w is None else np.array(w, float),
            r=r.copy(), m=m, inertia=0.5 * m * r * r,
            ids=np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64).copy(),
            alive=np.ones(n, np.bool_), ext_fx=zeros(), ext_fz=zeros(),
            x0=x.copy(), z0=z.copy(),
            layer=np.zeros(n, np.int16) if layer is None else np.asarray(layer, np.int16).copy(),
            fx=zeros(), fz=zeros(), tq=zeros(), xref=x.copy(), zref=z.copy(),
            removed_step=np.zeros(n, np.int64), status=np.zeros(n, np.int8),
            motion=_motion(n, fixed, vx, vz, w),
            material=_material(n, material),
        )

    def __len__(self):
        return self.x.shape[0]

    def permute(self, order: np.ndarray) -> None:
        """Keep only ``order`` (new -> old index), in that order, in every array."""
        for name in self.FIELDS:
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))


@dataclass
class Walls:
    """Rigid walls: straight segments and circular arcs, each with a name.

    Each wall has a velocity (m/s, translation only), friction coefficients for its
    contacts, and optionally a servo that sets its velocity along ``servo_dir`` so that
    the force the particles exert on it along ``-servo_dir`` tends to ``servo_target``.
    ``force`` (N) is the total force of the particles on each wall, updated every step.
    """

    names: list = field(default_factory=list)
    kind: list = field(default_factory=list)
    geom: list = field(default_factory=list)
    vel: list = field(default_factory=list)
    mu: list = field(default_factory=list)
    mu_r: list = field(default_factory=list)
    pipe: tuple | None = None  # (xc, zc, R) of the removal circle

    def _add(self, name, kind, geom, velocity, friction, rolling_friction):
        if name in self.names:
            raise ConfigError("walls.name", name, "a name not used by another wall")
        self.names.append(name)
        self.kind.append(kind)
        self.geom.append(list(geom) + [0.0] * (6 - len(geom)))
        self.vel.append(list(velocity))
        self.mu.append(np.nan if friction is None else float(friction))
        self.mu_r.append(np.nan if rolling_friction is None else float(rolling_friction))
        return len(self.names) - 1

    def add_segment(self, name, x0, z0, x1, z1, velocity=(0.0, 0.0), friction=None,
                    rolling_friction=None):
        """A straight wall from (x0, z0) to (x1, z1) (m). Friction ``None``: the model's."""
        if (x0, z0) == (x1, z1):
            raise ConfigError(f"walls.{name}", (x0, z0, x1, z1), "two distinct end points")
        return self._add(name, geometry.SEGMENT, (x0, z0, x1, z1), velocity, friction, rolling_friction)

    def add_arc(self, name, xc, zc, radius, theta0, span, velocity=(0.0, 0.0), friction=None,
                rolling_friction=None):
        """The arc of the circle (xc, zc, radius) from ``theta0`` ccw over ``span`` (rad)."""
        if not radius > 0.0:
            raise ConfigError(f"walls.{name}.radius", radius, "a radius > 0")
        if not 0.0 < span <= geometry.TWO_PI:
            raise ConfigError(f"walls.{name}.span", span, "an angle in (0, 2 pi]")
        return self._add(name, geometry.ARC, (xc, zc, radius, theta0, span), velocity, friction,
                         rolling_friction)

    def add_pipe(self, name, xc, zc, radius, opening_width=0.0, friction=None,
                 rolling_friction=None, remove_inside=True):
        """The pipe's outer surface with an opening of chord ``opening_width`` at its crown.

        The opening's two edges are rigid corners (the arc's end points). With
        ``remove_inside`` a particle whose centre enters the circle is removed and logged.
        """
        if not 0.0 <= opening_width < 2.0 * radius:
            raise ConfigError(f"walls.{name}.opening_width", opening_width,
                              f"a width in [0, {2.0 * radius}) m (the pipe's outer diameter)")
        half = math.asin(opening_width / (2.0 * radius))
        theta0 = 0.5 * math.pi + half
        span = geometry.TWO_PI - 2.0 * half
        idx = self.add_arc(name, xc, zc, radius, theta0, span, friction=friction,
                           rolling_friction=rolling_friction)
        if remove_inside:
            self.pipe = (float(xc), float(zc), float(radius))
        return idx

    def index(self, name) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ConfigError("wall", name, f"one of {self.names}") from None

    def arrays(self, model: ContactModel | None = None):
        """Kernel arrays: kind, geom, vel, mu, mu_r (wall friction defaults to the model's;
        without a model it stays NaN, and the kernel takes the touching particle's
        material friction)."""
        n = len(self.names)
        mu = np.array(self.mu, float) if n else np.zeros(0)
        mur = np.array(self.mu_r, float) if n else np.zeros(0)
        if model is not None:
            mu = np.where(np.isnan(mu), model.friction, mu)
            mur = np.where(np.isnan(mur), model.rolling_friction, mur)
        return (np.array(self.kind, np.int32).reshape(n),
                np.array(self.geom, float).reshape(n, 6),
                np.array(self.vel, float).reshape(n, 2), mu, mur)
