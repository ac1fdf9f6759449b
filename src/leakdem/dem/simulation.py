"""The DEM engine's Python layer: set up, advance with observers, read contacts, checkpoint.

A ``Simulation`` owns particles, walls and the neighbour lists. ``run`` advances in
chunks between observer calls; a chunk ends early when the neighbour list must be
rebuilt, which happens lazily at the start of the next chunk so that contact outputs
always match the current list. All physics is in ``kernels``; this layer only moves
arrays in and out and keeps the removal log.

One file of about 800 lines: the engine's facade is one class over the arrays the kernels
share (walls, openings, fixing, servos, the step loop, the checks), its methods the
engine's API; the checkpoint's layout and I/O are :mod:`.checkpoint`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from .. import defects
from ..errors import ConfigError, InstabilityError
from . import geometry, kernels, law, partition
from .geometry import closest_point
from .model import ContactModel, Materials, Particles, Walls

REMOVED_ERODED = 1
REMOVED_ESCAPED = 2


@dataclass(frozen=True)
class Contacts:
    """Active contacts at the current step (forces in N per metre of thickness).

    Ball-ball rows: ``i, j`` (current particle indices), ``id_i, id_j`` (persistent ids),
    ``cx, cz`` contact point (m), ``nx, nz`` unit normal from i to j, ``fn`` normal force
    (compression positive), ``fs`` shear force along ``t = (-nz, nx)``, ``fx, fz`` force on
    j from i, ``lx, lz`` branch vector centre_j - centre_i (m). Wall rows: ``wall_p``
    (particle index), ``wall_id`` (wall index), ``wall_cx, wall_cz``, ``wall_nx, wall_nz``
    (from wall to particle), ``wall_fn``, ``wall_fs``, ``wall_fx, wall_fz`` (on the particle).
    """

    i: np.ndarray
    j: np.ndarray
    id_i: np.ndarray
    id_j: np.ndarray
    cx: np.ndarray
    cz: np.ndarray
    nx: np.ndarray
    nz: np.ndarray
    fn: np.ndarray
    fs: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    lx: np.ndarray
    lz: np.ndarray
    wall_p: np.ndarray
    wall_id: np.ndarray
    wall_cx: np.ndarray
    wall_cz: np.ndarray
    wall_nx: np.ndarray
    wall_nz: np.ndarray
    wall_fn: np.ndarray
    wall_fs: np.ndarray
    wall_fx: np.ndarray
    wall_fz: np.ndarray

    def __len__(self):
        return self.i.shape[0]


def critical_timestep(particles: Particles, model: ContactModel | Materials, contacts: Contacts | None = None,
                      coordination: float = 4.0) -> float:
    """PFC-style critical timestep (s): ``min over bodies of sqrt(m / k_tran), sqrt(I / k_rot)``.

    ``k_tran`` sums ``kn + ks`` and ``k_rot`` sums ``ks d^2 + kr`` over a body's contacts,
    as PFC does, with the tangent stiffnesses of the kernels' own law function
    (``ContactModel.stiffness``) at each contact's overlap. Because the set of contacts
    changes, each body is credited with at least ``coordination`` contacts with an equal
    neighbour (linear: ``kn = E* t``; an overlap-dependent law: at its reference overlap,
    ``ContactModel.reference_overlap``), so the estimate is valid before contacts form
    and stays conservative while they do. With several materials (``Materials``) each
    contact takes its pair's row, and a body's credit is that of its stiffest pair row
    (its material with any material, itself included).
    """
    mats = Materials.of(model)
    mat = particles.material
    alive = particles.alive
    m = particles.m[alive]
    inertia = particles.inertia[alive]
    r = particles.r[alive]
    if m.size == 0:
        return math.inf
    kn0, ks0, kr0 = mats.stiffness(law.EQUAL, r, mat_a=mat[alive], mat_b=mat[alive])
    k_tran = coordination * (kn0 + ks0)
    k_rot = coordination * (ks0 * r * r + kr0)
    for j in range(mats.n if mats.n > 1 else 0):  # the stiffest row of each body's material
        knj, ksj, krj = mats.stiffness(law.EQUAL, r, mat_a=mat[alive], mat_b=j)
        k_tran = np.maximum(k_tran, coordination * (knj + ksj))
        k_rot = np.maximum(k_rot, coordination * (ksj * r * r + krj))
    if contacts is not None and len(contacts) + contacts.wall_p.shape[0] > 0:
        idx = np.cumsum(alive) - 1  # all-particle index -> alive index
        kt = np.zeros(m.shape)
        kr_ = np.zeros(m.shape)
        ra = particles.r[contacts.i]
        rb = particles.r[contacts.j]
        kn, ks, kr = mats.stiffness(law.PAIR, ra, rb, ra + rb - np.hypot(contacts.lx, contacts.lz),
                                    mat[contacts.i], mat[contacts.j])
        for body, rad in ((contacts.i, ra), (contacts.j, rb)):
            np.add.at(kt, idx[body], kn + ks)
            np.add.at(kr_, idx[body], ks * rad * rad + kr)
        wp = contacts.wall_p
        rw = particles.r[wp]
        knw, ksw, krw = mats.stiffness(law.WALL, rw, rw, rw - np.hypot(particles.x[wp] - contacts.wall_cx,
                                                                        particles.z[wp] - contacts.wall_cz), mat[wp])
        np.add.at(kt, idx[wp], knw + ksw)
        np.add.at(kr_, idx[wp], ksw * rw * rw + krw)
        k_tran = np.maximum(k_tran, kt)
        k_rot = np.maximum(k_rot, kr_)
    return float(min(np.sqrt(m / k_tran).min(), np.sqrt(inertia / k_rot).min()))


class Simulation:
    """A 2D DEM scene: particles, walls, a contact model, gravity and local damping.

    Parameters
    ----------
    particles : Particles
    walls : Walls
    model : ContactModel or Materials
        One contact model for every body, or one per material (``Particles.material``
        indexes ``Materials.models``). ``self.model`` is material 0's model,
        ``self.materials`` the table.
    dt : float, optional
        Timestep (s). Refused if above the critical estimate; default
        ``timestep_safety * critical_timestep``.
    timestep_safety : float
        Fraction of the critical step used when ``dt`` is not given (PFC's default 0.8).
    gravity : (float, float)
        Acceleration (m/s^2).
    local_damping : float
        PFC local damping coefficient alpha in [0, 1); 0 switches it off.
    skin : float, optional
        Verlet skin (m); default 0.5 x the mean radius.
    domain : (xmin, xmax, zmin, zmax), optional
        A particle whose centre leaves it is removed and logged as escaped. Default: the
        walls' and particles' bounding box grown by 1 m.
    max_overlap_ratio : float
        Overlap / smaller radius beyond which the run stops as unstable.
    """

    def __init__(self, particles: Particles, walls: Walls, model: ContactModel, dt=None,
                 timestep_safety=0.8, gravity=(0.0, -9.81), local_damping=0.0, skin=None,
                 domain=None, max_overlap_ratio=0.5, energy_check_interval=1000):
        self.p = particles
        self.walls = walls
        self._set_materials(model)
        if not 0.0 < timestep_safety <= 1.0:
            raise ConfigError("dem.timestep_safety", timestep_safety, "a fraction in (0, 1]")
        self.timestep_safety = float(timestep_safety)
        self.gravity = (float(gravity[0]), float(gravity[1]))
        self.set_local_damping(local_damping)
        rmean = float(particles.r.mean()) if len(particles) else 1.0
        self.skin = 0.5 * rmean if skin is None else float(skin)
        if not self.skin > 0.0:
            raise ConfigError("dem.skin", skin, "a length > 0 m")
        if not 0.0 < max_overlap_ratio <= 1.0:
            raise ConfigError("dem.max_overlap_ratio", max_overlap_ratio, "a fraction in (0, 1]")
        self.max_overlap_ratio = float(max_overlap_ratio)
        self.energy_check_interval = int(energy_check_interval)
        (self.wkind, self.wgeom, self.wvel, self.wmu, self.wmur) = walls.arrays()
        nw = len(walls.names)
        self.wforce = np.zeros((nw, 2))
        self.wdisp = np.zeros(nw)
        self.servo_target = np.zeros(nw)
        self.servo_dir = np.zeros((nw, 2))
        self.servo_gain = np.zeros(nw)
        self.servo_vmax = np.zeros(nw)
        self.pipe = np.array(walls.pipe if walls.pipe is not None else (0.0, 0.0, 0.0), float)
        self.domain = np.array(domain if domain is not None else self._default_domain(), float)
        self.rmax = float(particles.r.max()) if len(particles) else 1.0
        self.step = 0
        self.next_id = int(particles.ids.max()) + 1 if len(particles) else 0  # add_particles' next id
        self.time = 0.0
        self.clock_step = 0  # time = clock_time + (step - clock_step) * dt: no drift with chunking
        self.clock_time = 0.0
        self.flags = np.zeros(3, np.int64)
        self.removed = {k: [] for k in ("id", "step", "time", "mass", "x", "z", "kind")}
        self._lists_valid = False
        self.n_rebuilds = 0
        self.particle_steps = 0  # sum over steps of the live particle count: the cost measure
        empty_i = np.zeros(1, np.int64)
        self.nb_start, self.nb_j = empty_i, np.zeros(0, np.int32)
        self.hist = np.zeros((0, 2))
        self.ws_start, self.ws_wall = empty_i, np.zeros(0, np.int32)
        self.ws_hist = np.zeros((0, 2))
        self.out = np.zeros((0, 4))
        self.ws_out = np.zeros((0, 3))
        self.rebuild()
        self._resolve_dt(dt)

    # ------------------------------------------------------------------ set-up
    def _default_domain(self):
        xs, zs = [], []
        for k, g in zip(self.wkind, self.wgeom):
            if k == 0:
                xs += [g[0], g[2]]
                zs += [g[1], g[3]]
            else:
                xs += [g[0] - g[2], g[0] + g[2]]
                zs += [g[1] - g[2], g[1] + g[2]]
        if len(self.p):
            xs += [self.p.x.min(), self.p.x.max()]
            zs += [self.p.z.min(), self.p.z.max()]
        if not xs:
            return (-1.0, 1.0, -1.0, 1.0)
        return (min(xs) - 1.0, max(xs) + 1.0, min(zs) - 1.0, max(zs) + 1.0)

    def reset_clock(self) -> None:
        """Start counting steps, time and particle-steps from zero (e.g. at the start of leakage)."""
        self.step = 0
        self.particle_steps = 0
        self.time = 0.0
        self.clock_step = 0
        self.clock_time = 0.0
        self.hot[:] = -1  # stamps are step numbers, which start again here

    def _resolve_dt(self, dt):
        if hasattr(self, "step"):
            self.clock_step, self.clock_time = self.step, self.time
        crit = critical_timestep(self.p, self.materials, self.contacts())
        self.dt_critical = crit
        if dt is None:
            self.dt = self.timestep_safety * crit
        else:
            if not (isinstance(dt, (int, float)) and dt > 0.0 and math.isfinite(dt)):
                raise ConfigError("dem.dt", dt, "a timestep > 0 s")
            if dt > crit:
                raise ConfigError("dem.dt", dt, f"a timestep <= the critical estimate {crit:.4g} s")
            self.dt = float(dt)

    def set_local_damping(self, alpha: float) -> None:
        """PFC local damping coefficient; use during generation/equilibration only."""
        if not 0.0 <= alpha < 1.0:
            raise ConfigError("dem.local_damping", alpha, "a coefficient in [0, 1)")
        self.local_damping = float(alpha)

    def set_wall_velocity(self, name, vx, vz) -> None:
        """Prescribe wall ``name``'s velocity (m/s); a servo on it keeps controlling its
        own direction."""
        iw = self.walls.index(name)
        self._refuse_inactive(name, iw, "set_wall_velocity")
        self.wvel[iw] = (vx, vz)

    def fix(self, mask) -> None:
        """Fix the bodies in ``mask``: they are never integrated and keep their place;
        their velocity is set to zero. Contacts among fixed bodies are not computed."""
        mask = self._mask("fix", mask)
        p = self.p
        p.motion[mask] = kernels.FIXED
        self._regather = True
        p.vx[mask] = 0.0
        p.vz[mask] = 0.0
        p.w[mask] = 0.0

    def free(self, mask) -> None:
        """Release fixed bodies in ``mask``: integrated from the next step."""
        mask = self._mask("free", mask)
        self.p.motion[mask] = kernels.AWAKE

    def _mask(self, what, mask) -> np.ndarray:
        mask = np.asarray(mask, bool)
        if mask.shape != (len(self.p),):
            raise ConfigError(f"{what}.mask", f"shape {mask.shape}", f"a mask of {len(self.p)} booleans (one per particle)")
        return mask

    @property
    def n_awake(self) -> int:
        """Living bodies integrated this step (not fixed)."""
        p = self.p
        return int(np.count_nonzero(p.alive & (p.motion == kernels.AWAKE)))

    def set_servo(self, name, target_force, direction, gain, vmax) -> None:
        """Drive wall ``name`` along unit ``direction`` so that the particles push on it
        along ``-direction`` with ``target_force`` (N); speed ``gain * error`` (m/s per N),
        capped at ``vmax`` (m/s)."""
        iw = self.walls.index(name)
        self._refuse_inactive(name, iw, "set_servo")
        d = np.asarray(direction, float)
        d = d / np.linalg.norm(d)
        if not (target_force > 0 and gain > 0 and vmax > 0):
            raise ConfigError(f"servo.{name}", (target_force, gain, vmax), "target, gain and vmax > 0")
        self.servo_target[iw] = target_force
        self.servo_dir[iw] = d
        self.servo_gain[iw] = gain
        self.servo_vmax[iw] = vmax

    def clear_servo(self, name) -> None:
        iw = self.walls.index(name)
        self.servo_gain[iw] = 0.0
        self.wvel[iw] = 0.0

    def wall_force(self, name) -> np.ndarray:
        """Force (N) of the particles on wall ``name`` at the last step."""
        return self.wforce[self.walls.index(name)].copy()

    def set_timestep(self, dt) -> None:
        self._resolve_dt(dt)

    def set_model(self, model: ContactModel | Materials) -> None:
        """Switch the contact model (e.g. friction on after a frictionless compaction).

        Walls without their own friction take the new model's."""
        self._set_materials(model)
        _, _, _, self.wmu, self.wmur = self.walls.arrays()

    def _set_materials(self, model) -> None:
        mats = Materials.of(model)
        mat = self.p.material
        if len(self.p) and mat.max() >= mats.n:
            raise ConfigError("particles.material", int(mat.max()),
                              f"material indices in [0, {mats.n}) (the contact model has {mats.n} material(s))")
        self.materials = mats
        self.model = mats.models[0]

    def scale_radii(self, factor: float) -> None:
        """Grow (or shrink) every radius by ``factor``, keeping each particle's density;
        the neighbour lists are rebuilt since cut-offs change."""
        p = self.p
        density = p.m / (np.pi * p.r ** 2)
        p.r = p.r * factor
        p.m = density * np.pi * p.r ** 2
        p.inertia = 0.5 * p.m * p.r ** 2
        self.rmax = float(p.r.max()) if len(p) else self.rmax
        self.rebuild()

    def set_pipe_opening(self, name, width: float, wall_thickness: float = 0.0, angle: float = 0.0) -> None:
        """Open (or close, width 0) an opening of chord ``width`` (m) on arc wall ``name``,
        centred ``angle`` deg from the crown (positive towards +x; ``leakdem.defects``);
        from now on a particle whose centre enters the circle is removed.

        ``wall_thickness`` 0 keeps the pipe a zero-thickness arc whose opening edges are
        sharp corners. A thickness t > 0 (m) gives the pipe a wall: two radial faces
        ``<name>_edge_left/right`` from the outer radius R to R - t at the opening's edges
        (left: the counter-clockwise one) and the bore ``<name>_bore`` (the arc at R - t
        with the same opening angle), so a grain passes a slot of depth t before it is
        removed, at the bore."""
        self.set_pipe_openings(name, [(width, angle)], wall_thickness)

    def set_pipe_openings(self, name, openings, wall_thickness: float = 0.0) -> None:
        """Open several openings ``[(width m, angle deg), ...]`` on arc wall ``name`` (see
        ``set_pipe_opening``, which is the one-opening case). The solid wall between them
        is one arc per gap: ``name`` after the first opening, ``<name>_arc<k>`` after the
        k-th (counter-clockwise); with a wall thickness each opening k > 0 has faces
        ``<name>_edge<k>_left/right`` and each arc its bore ``<name>_bore<k>``. Walls
        already there keep their index and contact history; those left over from an
        earlier call with more openings become inert."""
        iw = self.walls.index(name)
        xc, zc, rad = self.wgeom[iw, :3]
        openings = [(float(w), float(a)) for w, a in openings]
        for w, a in openings:
            if not 0.0 <= w < 2.0 * rad:
                raise ConfigError(f"walls.{name}.opening_width", w,
                                  f"a width in [0, {2.0 * rad}) m (the pipe's outer diameter)")
            if not -defects.ANGLE_LIMIT <= a <= defects.ANGLE_LIMIT:
                raise ConfigError(f"walls.{name}.opening_angle", a, "an angle in [-180, 180] deg from the crown")
        if not 0.0 <= wall_thickness < rad:
            raise ConfigError("geometry.pipe_wall_thickness", wall_thickness,
                              f"a thickness in [0, {rad}) m (below the pipe's outer radius)")
        try:
            arcs = defects.solid_arcs(openings, rad)
        except ValueError as exc:
            raise ConfigError(f"walls.{name}.openings", openings, f"openings that do not overlap ({exc})") from None
        flag = 1.0 if wall_thickness > 0.0 else 0.0  # geometry flag 5: the arc leaves its ends to the faces
        inner = rad - wall_thickness
        rows = {}  # wall name -> (kind, geometry)
        # In this order (faces, then bores), so one opening appends its walls as before.
        for k, (theta0, span) in enumerate(arcs):
            rows[name if k == 0 else f"{name}_arc{k}"] = (geometry.ARC, (xc, zc, rad, theta0, span, flag))
        if wall_thickness > 0.0:
            for k, (w, a) in enumerate(openings):
                phi, half = defects.centre_theta(a), defects.half_angle(w, rad)
                for side, theta in (("left", phi + half), ("right", phi - half)):
                    c, s_ = math.cos(theta), math.sin(theta)
                    rows[f"{name}_edge{k if k else ''}_{side}"] = (
                        geometry.SEGMENT, (xc + rad * c, zc + rad * s_, xc + inner * c, zc + inner * s_))
            for k, (theta0, span) in enumerate(arcs):
                rows[f"{name}_bore" + (str(k) if k else "")] = (geometry.ARC, (xc, zc, inner, theta0, span, 1.0))
        self.wgeom[iw] = rows.pop(name)[1]
        self.walls.geom[iw] = self.wgeom[iw].tolist()
        for wname, (kind, geom) in rows.items():
            if wname in self.walls.names:
                j = self.walls.index(wname)
                self._set_wall_row(j, kind, geom)
            else:
                self._append_wall(wname, kind, geom, self.wmu[iw], self.wmur[iw])
        # Walls of an earlier call with more openings (or a thick wall) become inert arcs:
        # negative span, open ends, so no point is ever on them.
        extra = [n for n in self.walls.names if n.startswith(f"{name}_") and n not in rows
                 and (n[len(name) + 1:].startswith(("arc", "edge", "bore")))]
        for wname in extra:
            self._set_wall_row(self.walls.index(wname), geometry.ARC, (xc, zc, rad, 0.0, -1.0, 1.0))
        removal = inner if wall_thickness > 0.0 else rad
        self.pipe = np.array([xc, zc, removal])
        self.walls.pipe = (float(xc), float(zc), float(removal))
        self.rebuild()

    def _set_wall_row(self, j, kind, geom) -> None:
        self.wkind[j] = kind
        self.walls.kind[j] = kind
        self.wgeom[j] = list(geom) + [0.0] * (6 - len(geom))
        self.walls.geom[j] = self.wgeom[j].tolist()

    def _append_wall(self, name, kind, geom, mu, mu_r) -> None:
        """Add a fixed wall to a built simulation; the walls before it keep their index,
        state and contact history."""
        self.walls._add(name, kind, geom, (0.0, 0.0), mu, mu_r)
        row = np.array(self.walls.geom[-1], float)
        self.wkind = np.append(self.wkind, np.int32(kind)).astype(self.wkind.dtype)
        self.wgeom = np.vstack([self.wgeom, row[None, :]])
        self.wvel = np.vstack([self.wvel, np.zeros((1, 2))])
        self.wmu = np.append(self.wmu, float(mu))
        self.wmur = np.append(self.wmur, float(mu_r))
        self.wforce = np.vstack([self.wforce, np.zeros((1, 2))])
        self.wdisp = np.append(self.wdisp, 0.0)
        self.servo_target = np.append(self.servo_target, 0.0)
        self.servo_dir = np.vstack([self.servo_dir, np.zeros((1, 2))])
        self.servo_gain = np.append(self.servo_gain, 0.0)
        self.servo_vmax = np.append(self.servo_vmax, 0.0)

    # ------------------------------------------------------------------ scene changes
    def wall_active(self, name) -> bool:
        """Whether wall ``name`` is switched on (exerts forces)."""
        return bool(self.wkind[self.walls.index(name)] < geometry.INACTIVE)

    def _refuse_inactive(self, name, iw, what) -> None:
        # An inactive wall must stay at rest: the kernel moves a segment by its kind.
        if self.wkind[iw] >= geometry.INACTIVE:
            raise ConfigError(f"walls.{name}", "inactive", f"an active wall for {what} (set_wall_active first)")

    def set_wall_active(self, name, active: bool) -> None:
        """Switch wall ``name`` on or off during a run, keeping every wall's index.

        An inactive wall exerts no force and is skipped by the wall-pair search; its
        particle-wall histories are dropped, every other contact history is kept. It must
        be at rest when switched off (no prescribed velocity, no servo), and stays so."""
        iw = self.walls.index(name)
        if not isinstance(active, (bool, np.bool_)):
            raise ConfigError(f"walls.{name}.active", active, "True or False")
        if bool(active) == self.wall_active(name):
            return
        if not active and (np.any(self.wvel[iw] != 0.0) or self.servo_gain[iw] > 0.0):
            raise ConfigError(f"walls.{name}.active", False,
                              f"a wall at rest before it is switched off (velocity {self.wvel[iw].tolist()} m/s, "
                              f"servo gain {self.servo_gain[iw]}): set_wall_velocity(name, 0, 0) and clear_servo first")
        self.wkind[iw] += -geometry.INACTIVE if active else geometry.INACTIVE
        self.walls.kind[iw] = int(self.wkind[iw])
        self.wforce[iw] = 0.0
        self.rebuild()

    def add_particles(self, x, z, r, density, vx=None, vz=None, w=None, layer=None, fixed=None,
                      material=None) -> np.ndarray:
        """Insert disks into the running scene; return their new persistent ids.

        Every per-particle array (``Particles.FIELDS``) grows by the new disks' values
        from ``Particles.create``; the lists are rebuilt and every existing contact
        history is kept. The new disks must lie inside the domain and not be smaller or
        lighter than the running timestep allows (their own critical estimate >= dt);
        placing them without overlap is the caller's task (see ``scene.Pourer``). ``fixed``
        marks disks that are never integrated (``Particles.create``)."""
        new = Particles.create(x, z, r, density, vx=vx, vz=vz, w=w, layer=layer, fixed=fixed, material=material)
        n_new = len(new)
        if n_new == 0:
            return np.zeros(0, np.int64)
        x0, x1, z0, z1 = self.domain
        for key, v, lo, hi in (("x", new.x, x0, x1), ("z", new.z, z0, z1)):
            bad = ~(np.isfinite(v) & (v > lo) & (v < hi))
            if bad.any():
                raise ConfigError(f"add_particles.{key}", float(v[bad][0]), f"a position inside the domain ({lo:.4g}, {hi:.4g}) m")
        if len(new) and new.material.max() >= self.materials.n:
            raise ConfigError("add_particles.material", int(new.material.max()),
                              f"material indices in [0, {self.materials.n})")
        crit = critical_timestep(new, self.materials)
        if self.dt > crit:
            raise ConfigError("add_particles.r", float(new.r.min()),
                              f"disks whose critical step ({crit:.4g} s) is at least the running dt {self.dt:.4g} s "
                              "(set_timestep first)")
        new.ids = np.arange(self.next_id, self.next_id + n_new, dtype=np.int64)
        self.next_id += n_new
        p = self.p
        for name in Particles.FIELDS:
            old = getattr(p, name)
            setattr(p, name, np.ascontiguousarray(np.concatenate([old, getattr(new, name).astype(old.dtype)])))
        # The new rows have no pairs yet: extend the CSR offsets so that the rebuild
        # carries every existing history over by pair identity.
        self.nb_start = np.concatenate([self.nb_start, np.full(n_new, self.nb_start[-1])])
        self.ws_start = np.concatenate([self.ws_start, np.full(n_new, self.ws_start[-1])])
        self.rmax = max(self.rmax, float(new.r.max()))
        self.rebuild()
        return new.ids.copy()

    def delete(self, mask: np.ndarray) -> int:
        """Delete the particles in ``mask`` (e.g. levelling a surface); not logged as removed."""
        mask = np.asarray(mask, bool) & self.p.alive
        self.p.alive[mask] = False
        self.rebuild()
        return int(mask.sum())

    # ------------------------------------------------------------------ lists
    def rebuild(self, evaluate: bool = True) -> None:
        """Compact, spatially sort and rebuild the neighbour and wall lists.

        With ``evaluate`` the contact forces are recomputed for the new list, so contact
        queries stay valid; ``run`` skips that, since its next step computes them anyway."""
        p = self.p
        cell = 2.0 * self.rmax + self.skin
        xmin, xmax, zmin, zmax = self.domain
        ncx = max(1, int(math.ceil((xmax - xmin) / cell)))
        ncz = max(1, int(math.ceil((zmax - zmin) / cell)))
        order, cell_start, cell_of = partition.cell_sort(p.x, p.z, p.alive, xmin, zmin, cell, ncx, ncz)
        old = (self.nb_start, self.nb_j, self.hist, self.ws_start, self.ws_wall, self.ws_hist)
        old_out, old_ws_out = self.out, self.ws_out
        n_old = len(p)
        p.permute(order)
        self.nb_start, self.nb_j = partition.build_pairs(p.x, p.z, p.r, cell_of, cell_start,
                                                         ncx, ncz, self.skin)
        # Forces are carried with the history: a contact between two still bodies is not
        # recomputed by the next step.
        self.hist, self.out = partition.transfer_pair_history(
            order, self.nb_start, self.nb_j, _sized_csr(old[0], n_old), old[1], old[2], old_out)
        self.rv_start, self.rv_k = partition.reverse_index(len(p), self.nb_j)
        self.ws_start, self.ws_p, self.ws_wall, self.ws_hist, self.ws_out = partition.build_wall_pairs(
            p.x, p.z, p.r, self.wkind, self.wgeom, self.skin, order, _sized_csr(old[3], n_old),
            old[4], old[5], old_ws_out)
        self._new_still_bookkeeping()
        p.xref = p.x.copy()
        p.zref = p.z.copy()
        self.wdisp[:] = 0.0
        self.flags[1] = 0
        self.n_rebuilds += 1
        self._lists_valid = True
        if evaluate:
            self._evaluate_forces()

    def _new_still_bookkeeping(self) -> None:
        """Per-body scratch of the still-body shortcuts (``kernels._mark_hot``): rebuilt
        with the lists, never saved; the next step gathers every body's forces."""
        n = len(self.p)
        self.hot = np.full(n, -1, np.int64)
        self.ext_seen = np.zeros((n, 2))
        self.nb_i = np.repeat(np.arange(n, dtype=np.int32), np.diff(self.nb_start))
        self._regather = True

    def _evaluate_forces(self) -> None:
        """Contact outputs at the current state without advancing (history untouched)."""
        p = self.p
        status = p.status.copy()
        flags = self.flags.copy()
        mats = self.materials
        law, coef = mats.law_code, mats.table()
        # Every contact is evaluated, still bodies' included (all treated as awake).
        awake = np.zeros(len(p), np.int8)
        parts = np.empty(nb.get_num_threads() + 1, np.uint64)
        kernels._even(len(p), parts)
        kernels._pair_forces(parts, p.x, p.z, p.vx, p.vz, p.w, p.r, p.m, p.alive, awake,
                             False, self.hot, 0, self.nb_start, self.nb_j, self.hist.copy(),
                             self.out, status, flags, law, coef, mats.n, p.material, 0.0, 1.0)
        kernels._wall_forces(p.x, p.z, p.vx, p.vz, p.w, p.r, p.m, p.alive, awake, self.ws_p,
                             self.ws_wall, self.ws_hist.copy(), self.ws_out, self.wkind,
                             self.wgeom, self.wvel, np.ones(self.wkind.shape[0], np.bool_),
                             self.wmu, self.wmur, status, flags, law, coef, mats.n, p.material, 0.0, 1.0)

    # ------------------------------------------------------------------ running
    def run(self, n_steps: int, observers=(), progress=None) -> None:
        """Advance ``n_steps`` steps.

        ``observers`` is a sequence of ``(interval, callable)``; each callable gets the
        simulation after every step whose global index is a multiple of its interval.
        ``progress``, if given, is called with the number of steps just done.
        """
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ConfigError("steps", n_steps, "a number of steps >= 0")
        target = self.step + n_steps
        next_energy = self.step + self.energy_check_interval
        while self.step < target:
            stop = target
            for interval, _ in observers:
                stop = min(stop, (self.step // interval + 1) * interval)
            while self.step < stop:
                if not self._lists_valid:
                    self.rebuild(evaluate=False)
                done = self._advance(stop - self.step)
                if progress is not None and done:
                    progress(done)
            if self.step >= next_energy:
                self.check_energy()
                next_energy = self.step + self.energy_check_interval
            for interval, fn in observers:
                if self.step % interval == 0:
                    fn(self)

    def _advance(self, n: int) -> int:
        p = self.p
        before = self.step
        n_alive = int(p.alive.sum())
        any_still = bool(np.any(p.motion != kernels.AWAKE))
        m = self.materials
        done, code = kernels.advance(
            n, self.step, p.x, p.z, p.vx, p.vz, p.w, p.r, p.m, p.inertia, p.alive, p.ext_fx,
            p.ext_fz, p.fx, p.fz, p.tq, p.xref, p.zref, p.removed_step, p.status,
            self.flags, self.nb_start, self.nb_j, self.hist, self.out, self.rv_start, self.rv_k,
            self.ws_start, self.ws_p, self.ws_wall, self.ws_hist, self.ws_out,
            self.wkind, self.wgeom, self.wvel, self.wmu, self.wmur, self.wforce, self.wdisp,
            self.servo_target, self.servo_dir, self.servo_gain, self.servo_vmax, self.pipe,
            self.domain, m.law_code, m.table(), m.n, p.material, self.dt, self.gravity[0],
            self.gravity[1], self.local_damping, 0.5 * self.skin, self.max_overlap_ratio,
            p.motion, any_still, self.nb_i, self.hot, self.ext_seen, self._regather,
            nb.get_num_threads())
        if done:
            self._regather = False
        self.step += done
        self.particle_steps += done * n_alive
        self.time = self.clock_time + (self.step - self.clock_step) * self.dt
        self._log_removals(before)
        if code == kernels.UNSTABLE:
            self._raise_instability()
        if code == kernels.NEEDS_REBUILD:
            self._lists_valid = False
        return done

    def _log_removals(self, before: int) -> None:
        if self.flags[2] == 0:  # nothing removed in this chunk: skip the O(N) scan
            return
        self.flags[2] = 0
        p = self.p
        new = (~p.alive) & ((p.removed_step > before) | (p.removed_step < -before - 1))
        if not new.any():
            return
        idx = np.nonzero(new)[0]
        step = p.removed_step[idx]
        eroded = step > 0
        s = np.where(eroded, step, -step - 1)
        log = self.removed
        log["id"].extend(p.ids[idx].tolist())
        log["step"].extend(s.tolist())
        log["time"].extend((self.time - (self.step - s) * self.dt).tolist())
        log["mass"].extend(p.m[idx].tolist())
        log["x"].extend(p.x[idx].tolist())
        log["z"].extend(p.z[idx].tolist())
        log["kind"].extend(np.where(eroded, REMOVED_ERODED, REMOVED_ESCAPED).tolist())

    def _raise_instability(self):
        p = self.p
        bad = np.nonzero(p.status)[0]
        i = int(bad[0]) if bad.size else -1
        code = int(p.status[i]) if bad.size else 0
        what = {kernels.BAD_OVERLAP: f"overlap above {self.max_overlap_ratio} x radius",
                kernels.BAD_NONFINITE: "non-finite position or velocity"}.get(code, "unknown")
        pid = int(p.ids[i]) if bad.size else None
        raise InstabilityError(
            f"simulation unstable at step {self.step + 1}: particle id {pid} "
            f"(x = {p.x[i]:.4g} m, z = {p.z[i]:.4g} m): {what}; dt = {self.dt:.3g} s, "
            f"critical estimate {self.dt_critical:.3g} s", step=self.step + 1, particle_id=pid,
            quantity=what)

    def check_energy(self):
        """Raise InstabilityError if the kinetic energy is non-finite or above 10 x the
        potential energy of the domain (run() calls it every energy_check_interval steps)."""
        ke = self.kinetic_energy()
        alive = self.p.alive
        height = self.domain[3] - self.domain[2]
        g = math.hypot(*self.gravity) or 9.81
        # No passive granular process can turn more than the whole potential energy in
        # the domain into motion; ten times that is a blow-up.
        bound = 10.0 * float(self.p.m[alive].sum()) * g * height + 1e-12
        if not math.isfinite(ke) or ke > bound:
            # Name the most energetic particle, as the kernel's checks name theirs.
            p = self.p
            e = 0.5 * (p.m * (p.vx ** 2 + p.vz ** 2) + p.inertia * p.w ** 2)
            i = int(np.argmax(np.where(alive, np.nan_to_num(e, nan=np.inf), -1.0)))
            pid = int(p.ids[i])
            raise InstabilityError(
                f"simulation unstable at step {self.step}: kinetic energy {ke:.4g} J/m exceeds "
                f"{bound:.4g} J/m (10 x the potential energy of the domain); most energetic: "
                f"particle id {pid} (x = {p.x[i]:.4g} m, z = {p.z[i]:.4g} m) with {e[i]:.4g} J/m",
                step=self.step, particle_id=pid, quantity="kinetic energy")

    # ------------------------------------------------------------------ queries
    @property
    def n_alive(self) -> int:
        return int(self.p.alive.sum())

    def kinetic_energy(self) -> float:
        p = self.p
        a = p.alive
        return float(0.5 * np.sum(p.m[a] * (p.vx[a] ** 2 + p.vz[a] ** 2))
                     + 0.5 * np.sum(p.inertia[a] * p.w[a] ** 2))

    def unbalanced_force_ratio(self) -> float:
        """PFC mean ratio: mean unbalanced force / mean contact force over living bodies
        that are not fixed (a fixed body's net force is a support's reaction)."""
        p = self.p
        a = p.alive & (p.motion != kernels.FIXED)
        fcon = kernels.contact_force_sums(len(p), self.nb_start, self.out, self.rv_start,
                                          self.rv_k, self.ws_start, self.ws_out)[a]
        if fcon.size == 0 or fcon.mean() == 0.0:
            return math.inf
        return float(np.mean(np.hypot(p.fx[a], p.fz[a])) / np.mean(fcon))

    def removed_log(self) -> dict:
        """Removal log as arrays: id, step, time (s), mass (kg), x, z (m), kind."""
        return {k: np.asarray(v) for k, v in self.removed.items()}

    def contacts(self) -> Contacts:
        """The active contacts (overlap > 0) with their forces from the last step."""
        p = self.p
        counts = np.diff(self.nb_start)
        a = np.repeat(np.arange(len(p)), counts)
        b = self.nb_j.astype(np.int64)
        lx = p.x[b] - p.x[a]
        lz = p.z[b] - p.z[a]
        d = np.hypot(lx, lz)
        act = (d < p.r[a] + p.r[b]) & p.alive[a] & p.alive[b] & (d > 0)
        a, b, lx, lz, d = a[act], b[act], lx[act], lz[act], d[act]
        fx = self.out[act, 0]
        fz = self.out[act, 1]
        nx = lx / d
        nz = lz / d
        ov = p.r[a] + p.r[b] - d
        ca = p.r[a] - 0.5 * ov
        wp = self.ws_p
        wfx, wfz = self.ws_out[:, 0], self.ws_out[:, 1]
        wact = ((wfx != 0.0) | (wfz != 0.0)) & p.alive[wp]
        wp = wp[wact]
        wid = self.ws_wall[wact].astype(np.int64)
        wfx, wfz = wfx[wact], wfz[wact]
        cpx = np.empty(wp.shape)
        cpz = np.empty(wp.shape)
        for k in range(wp.shape[0]):
            cpx[k], cpz[k] = _closest(self.wkind[wid[k]], self.wgeom[wid[k]], p.x[wp[k]], p.z[wp[k]])
        wdx = p.x[wp] - cpx
        wdz = p.z[wp] - cpz
        wd = np.hypot(wdx, wdz)
        wd[wd == 0] = 1.0
        wnx, wnz = wdx / wd, wdz / wd
        return Contacts(
            i=a, j=b, id_i=p.ids[a], id_j=p.ids[b], cx=p.x[a] + ca * nx, cz=p.z[a] + ca * nz,
            nx=nx, nz=nz, fn=fx * nx + fz * nz, fs=-fx * nz + fz * nx, fx=fx, fz=fz, lx=lx, lz=lz,
            wall_p=wp, wall_id=wid, wall_cx=cpx, wall_cz=cpz, wall_nx=wnx, wall_nz=wnz,
            wall_fn=wfx * wnx + wfz * wnz, wall_fs=-wfx * wnz + wfz * wnx, wall_fx=wfx, wall_fz=wfz)

    # ------------------------------------------------------------------ checkpoints
    # The state's layout on disk is leakdem.dem.checkpoint's; these are its entry points.
    def save_checkpoint(self, path, attrs: dict | None = None) -> None:
        """Write the complete state to HDF5, atomically (:func:`.checkpoint.save_checkpoint`):
        a run loaded from it continues bit-identically to one that never stopped."""
        from .checkpoint import save_checkpoint
        save_checkpoint(self, path, attrs)

    def write_state(self, group) -> None:
        """Store the complete state in HDF5 group ``group`` (:func:`.checkpoint.write_state`)."""
        from .checkpoint import write_state
        write_state(self, group)

    @classmethod
    def load_checkpoint(cls, path) -> "Simulation":
        """Rebuild a ``Simulation`` exactly as it was saved (:func:`.checkpoint.load_checkpoint`)."""
        from .checkpoint import load_checkpoint
        return load_checkpoint(cls, path)

    @classmethod
    def read_state(cls, group) -> "Simulation":
        """Rebuild a ``Simulation`` from a group written by ``write_state``."""
        from .checkpoint import read_state
        return read_state(cls, group)


def _sized_csr(start: np.ndarray, n: int) -> np.ndarray:
    """``start`` if it is a CSR over ``n`` rows, else an empty CSR over ``n`` rows (first build)."""
    return start if start.shape[0] == n + 1 else np.zeros(n + 1, np.int64)


@nb.njit(cache=True)
def _closest(kind, g, px, pz):
    return closest_point(kind, g, px, pz)
