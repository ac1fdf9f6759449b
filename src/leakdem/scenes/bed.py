"""Bed generation (paper Figure 4): the 8 m x 4 m box of sand around the closed pipe.

Method: radius expansion, then deposition.

1. Radii are drawn uniform in [r_min, r_max] x particle_scale until their solid area
   equals (1 - porosity) of the fill region (box up to ``height + fill_margin`` minus the
   pipe); the disks start on a lattice at a fraction of their size, so none overlap.
2. Frictionless compaction: with friction and rolling resistance switched off, no
   gravity, a lid on top and local damping 0.7, the radii grow to full size. Frictionless
   disks cannot lock a loose arch, so the packing reaches the density the radii imply;
   if the interior porosity still misses the target, all radii are rescaled by the
   small factor that closes the gap (recorded as ``radius_correction``).
3. Deposition: the lid goes, gravity and the Table 2 friction and rolling resistance come
   on, and the bed is equilibrated with local damping until the mean unbalanced-force
   ratio falls below ``ratio_tolerance``.
4. Levelling: particles whose centre lies above the surface height are deleted, then the
   bed is equilibrated again; the final ratio is recorded.

Expansion is preferred to pure deposition because deposition with friction locks in a
looser packing (porosity well above 0.16 for these disks), and the paper's porosity is
close to the frictionless random close packing of this size range.

Layered ground (``particles.layers``): step 1 is done band by band, each layer's radii
and density filling ``(1 - porosity)`` of its own band (the top layer's band reaching the
fill height) on a lattice of its own, all shrunk by one factor so that the common
expansion brings every layer to full size at once. The disks stay in their bands through
compaction, and deposition moves them by the bed's small settlement; the interfaces after
levelling are measured (``layer_interfaces``) and recorded beside the configured ones.
``Particles.layer`` then holds each disk's ground layer (0 = bottom) instead of the
picture colour bands. Every layer has the one contact model of the bed.
"""
from __future__ import annotations

import dataclasses
import json
import logging
import math
import time

import numpy as np

from ..config import SceneConfig
from ..dem import ContactModel, Particles, Simulation, Walls
from ..dem.model import Materials
from .. import interrupt
from ..errors import ConfigError
from ..artefacts import BED, open_artefact
from ..errors import RunFailedError
from ..io import atomic_h5, provenance, write_dataset
from ..measure import coordination_number, stress_grid
from ..measure.porosity import solid_raster
from ..progress import bar as bar_

log = logging.getLogger(__name__)

KIND = BED  # the artefact kind


class GenerationError(RunFailedError):
    """The bed did not reach its target; says what was reached."""


def _draw_radii(rng, area, rmin, rmax):
    mean_area = math.pi * (rmin * rmin + rmin * rmax + rmax * rmax) / 3.0
    n_guess = int(area / mean_area * 1.05) + 16
    r = rng.uniform(rmin, rmax, n_guess)
    cum = np.cumsum(math.pi * r * r)
    n = int(np.searchsorted(cum, area)) + 1
    while n > r.size:  # rare: draw more
        r = np.concatenate([r, rng.uniform(rmin, rmax, n_guess)])
        cum = np.cumsum(math.pi * r * r)
        n = int(np.searchsorted(cum, area)) + 1
    return r[:n]


def _lattice_sites(n, width, height, xc, zc, rp, rng):
    area = width * height - math.pi * rp * rp
    pitch = math.sqrt(area / n)
    for _ in range(200):
        nx = int(width // pitch)
        nz = int(height // pitch)
        gx, gz = np.meshgrid((np.arange(nx) + 0.5) * width / nx, (np.arange(nz) + 0.5) * height / nz)
        x, z = gx.ravel(), gz.ravel()
        step = min(width / nx, height / nz)
        keep = np.hypot(x - xc, z - zc) > rp + 0.5 * step
        if keep.sum() >= n:
            idx = np.sort(rng.choice(np.nonzero(keep)[0], n, replace=False))
            return x[idx], z[idx], step
        pitch *= 0.99
    raise GenerationError(f"could not place {n} particles in the fill region")


def _disk_area_below(z, xc_zc_rp):
    """Area of the pipe disk below height ``z`` (m^2)."""
    _, zc, rp = xc_zc_rp
    t = min(max((z - zc) / rp, -1.0), 1.0)
    return rp * rp * (t * math.sqrt(1.0 - t * t) + math.asin(t) + 0.5 * math.pi)


def _band_sites(n, width, z0, z1, pipe, rng):
    """``n`` lattice sites in the band ``z0 < z < z1`` outside the pipe, and the step."""
    xc, zc, rp = pipe
    height = z1 - z0
    area = width * height - (_disk_area_below(z1, pipe) - _disk_area_below(z0, pipe))
    pitch = math.sqrt(area / n)
    for _ in range(200):
        nx = max(1, int(width // pitch))
        nz = max(1, int(height // pitch))
        gx, gz = np.meshgrid((np.arange(nx) + 0.5) * width / nx, z0 + (np.arange(nz) + 0.5) * height / nz)
        x, z = gx.ravel(), gz.ravel()
        step = min(width / nx, height / nz)
        keep = np.hypot(x - xc, z - zc) > rp + 0.5 * step
        if keep.sum() >= n:
            idx = np.sort(rng.choice(np.nonzero(keep)[0], n, replace=False))
            return x[idx], z[idx], step, area
        pitch *= 0.99
    raise GenerationError(f"could not place {n} particles in the band {z0:g} < z < {z1:g} m")


def per_layer_contact(cfg: SceneConfig) -> bool:
    """Whether some ground layer carries its own contact parameters (a material per layer)."""
    return any(layer.contact for layer in cfg.particles.layers)


def scene_materials(cfg: SceneConfig) -> Materials:
    """The bed's contact materials: the contact section alone, or with per-layer contact
    parameters one material per ground layer (material k = layer k, the section's keys
    overridden by the layer's), mixed between layers by ``model.MIXING``'s rule."""
    if not per_layer_contact(cfg):
        return Materials.of(cfg.contact)
    return Materials(tuple(dataclasses.replace(cfg.contact, **layer.contact) for layer in cfg.particles.layers))


def _frictionless(mats: Materials) -> Materials:
    return Materials(tuple(dataclasses.replace(m, friction=0.0, rolling_friction=0.0) for m in mats.models))


def ground_layers(cfg: SceneConfig):
    """The configured layers as records: name, band (m), radii (m, scaled), density,
    mean diameter, and the contact parameters the layer's grains use (its own material
    with per-layer contact parameters, else the section's: ``per_layer``)."""
    pc = cfg.particles
    own = per_layer_contact(cfg)
    mats = scene_materials(cfg)
    out = []
    for k, (z0, z1, layer) in enumerate(pc.bands(cfg.geometry.height)):
        c = mats.models[k if own else 0]
        rmin, rmax = layer.r_min * pc.particle_scale, layer.r_max * pc.particle_scale
        out.append({"name": layer.name, "z_bottom": z0, "z_top": z1, "r_min": rmin, "r_max": rmax,
                    "density": layer.density, "mean_diameter": rmin + rmax,
                    "contact": {**{f: getattr(c, f) for f in ("law", "source", "friction", "rolling_friction",
                                                           "stiffness_ratio", "e_star", "normal_damping",
                                                           "shear_damping", "poisson_ratio", "dashpot_mode")},
                                "per_layer": own, "overrides": dict(layer.contact)}})
    return out


def _layered_fill(cfg: SceneConfig, rng, fill_h):
    """Radii, lattice sites, densities and layer indices of a layered fill, and the one
    shrink factor that keeps every layer's disks apart on its own lattice."""
    g, bc = cfg.geometry, cfg.bed
    pipe = (g.pipe_x, g.pipe_z, g.pipe_radius)
    xs, zs, rs, rho, lay = [], [], [], [], []
    shrink = math.inf
    layers = ground_layers(cfg)
    for k, L in enumerate(layers):
        z1 = fill_h if k == len(layers) - 1 else L["z_top"]
        area = g.width * (z1 - L["z_bottom"]) - (_disk_area_below(z1, pipe) - _disk_area_below(L["z_bottom"], pipe))
        r = _draw_radii(rng, (1.0 - bc.porosity) * area, L["r_min"], L["r_max"])
        x, z, step, _ = _band_sites(r.size, g.width, L["z_bottom"], z1, pipe, rng)
        shrink = min(shrink, 0.98 * step / (2.0 * L["r_max"]))
        xs.append(x), zs.append(z), rs.append(r)
        rho.append(np.full(r.size, L["density"])), lay.append(np.full(r.size, k))
    return (np.concatenate(xs), np.concatenate(zs), np.concatenate(rs), np.concatenate(rho),
            np.concatenate(lay), shrink)


def layer_interfaces(x, z, r, layer, cfg: SceneConfig):
    """Measured height of each interface between layers ``k`` and ``k + 1`` (m): where the
    share of the solid area (by centre) that belongs to layers ``<= k`` crosses one half,
    in horizontal slabs one coarser-layer diameter thick, away from the side walls and
    from the pipe's column (``interior_margin`` mean diameters of their layers)."""
    g = cfg.geometry
    layers = ground_layers(cfg)
    area = np.pi * r * r
    out = []
    for k in range(len(layers) - 1):
        d = max(layers[k]["mean_diameter"], layers[k + 1]["mean_diameter"])
        margin = cfg.bed.interior_margin * d
        sel = ((x > margin) & (x < g.width - margin)
               & (np.abs(x - g.pipe_x) > g.pipe_radius + margin))
        zi = layers[k]["z_top"]
        edges = np.arange(zi - 10 * d, zi + 10 * d + 1e-12, d)
        low, _ = np.histogram(z[sel & (layer <= k)], edges, weights=area[sel & (layer <= k)])
        tot, _ = np.histogram(z[sel], edges, weights=area[sel])
        frac = np.where(tot > 0, low / np.maximum(tot, 1e-300), np.nan)
        mid = 0.5 * (edges[1:] + edges[:-1])
        cross = [j for j in range(frac.size - 1) if frac[j] >= 0.5 > frac[j + 1]]
        if not cross:
            out.append(float("nan"))
            continue
        j = min(cross, key=lambda j: abs(mid[j] - zi))
        t = (frac[j] - 0.5) / (frac[j] - frac[j + 1])
        out.append(float(mid[j] + t * (mid[j + 1] - mid[j])))
    return out


def _interior_mask(cfg: SceneConfig, margin):
    g = cfg.geometry

    def mask(X, Z):
        return ((X > margin) & (X < g.width - margin) & (Z > margin) & (Z < g.height - margin)
                & (np.hypot(X - g.pipe_x, Z - g.pipe_z) > g.pipe_radius + margin))
    return mask


def interior_porosity(x, z, r, cfg: SceneConfig, top=None):
    """Porosity at least ``interior_margin`` mean diameters from walls, pipe and surface."""
    g = cfg.geometry
    margin = cfg.bed.interior_margin * cfg.particles.mean_diameter
    top = g.height if top is None else top
    res = 0.1 * float(r.min())
    solid = solid_raster(x, z, r, (0.0, g.width, 0.0, top), res)
    nz, nx = solid.shape
    X = (np.arange(nx) + 0.5) * res
    Z = (np.arange(nz) + 0.5) * res
    keep = _interior_mask(dataclasses.replace(cfg, geometry=dataclasses.replace(g, height=top)), margin)(
        X[None, :], Z[:, None])
    return float(1.0 - solid[keep].mean())


def stop_poll(sim: Simulation, label: str):
    """A ``Simulation.run`` progress callback that ends the run between two kernel calls
    once a stop was requested (SIGTERM, SIGINT: ``leakdem.interrupt``)."""
    def poll(_done):
        if interrupt.requested() is not None:
            interrupt.check(f"at step {sim.step} of the {label}")
    return poll


def _relax(sim: Simulation, tol: float, max_steps: int, check_every: int, label: str,
           bar=None) -> float:
    ratio = math.inf
    done = 0
    poll = stop_poll(sim, label)
    while done < max_steps:
        sim.run(check_every, progress=poll)
        done += check_every
        ratio = sim.unbalanced_force_ratio()
        if bar is not None:
            bar.update(check_every)
            bar.set_postfix_str(f"{label}, force ratio {ratio:.1e} -> {tol:.0e}", refresh=False)
        if ratio < tol:
            break
    log.info("%s: %d steps, mean unbalanced-force ratio %.3g", label, done, ratio)
    return ratio


def expand_and_compact(sim: Simulation, shrink: float, porosity_of, bc, report: dict,
                       progress=None, bar=None) -> float:
    """Grow radii by ``1 / shrink`` (frictionless sim, no gravity), relax, then correct
    the radii until ``porosity_of(sim)`` is within half the tolerance of ``bc.porosity``.

    Raises ``GenerationError`` if the packing jams short of the target (mean overlap above
    ``bc.max_mean_overlap``). Returns the porosity reached.
    """
    n_growth = 50
    factor = (1.0 / shrink) ** (1.0 / n_growth)
    per = max(1, bc.expansion_steps // n_growth)
    poll = stop_poll(sim, "radius expansion")
    for _ in range(n_growth):
        sim.scale_radii(factor)
        sim.run(per, progress=poll)
        if bar is not None:
            bar.update(per)
            bar.set_postfix_str("radius expansion", refresh=False)
        if progress:
            progress("expansion", sim)
    _relax(sim, 1e-3, bc.max_steps, 1000, "compaction", bar)
    correction = 1.0
    n_int = porosity_of(sim)
    for _ in range(4):
        if abs(n_int - bc.porosity) <= 0.5 * bc.porosity_tolerance:
            break
        f = math.sqrt((1.0 - bc.porosity) / (1.0 - n_int))
        correction *= f
        sim.scale_radii(f)
        _relax(sim, 1e-3, bc.max_steps, 1000, "porosity correction", bar)
        n_int = porosity_of(sim)
    sim.set_timestep(None)  # masses grew: the critical step did too
    c = sim.contacts()
    overlap = (sim.p.r[c.i] + sim.p.r[c.j] - np.hypot(c.lx, c.lz)) / np.minimum(sim.p.r[c.i], sim.p.r[c.j])
    mean_overlap = float(overlap.mean()) if overlap.size else 0.0
    report["mean_overlap_after_compaction"] = mean_overlap
    report["radius_correction"] = correction
    report["porosity_after_compaction"] = n_int
    log.info("compaction: porosity %.4f, radius correction %.4f, mean overlap %.2e", n_int,
             correction, mean_overlap)
    if mean_overlap > bc.max_mean_overlap:
        raise GenerationError(
            f"porosity {bc.porosity} (bed.porosity) cannot be reached without overlaps: the "
            f"packing jams at porosity {n_int:.4f} with mean overlap {mean_overlap:.4f} x "
            f"radius (bed.max_mean_overlap = {bc.max_mean_overlap}); nothing written")
    return n_int


def _walls(cfg: SceneConfig, lid_height=None) -> Walls:
    g = cfg.geometry
    mu = cfg.bed.wall_friction
    top = g.height * 2.0 if lid_height is None else lid_height
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, g.width, 0.0, friction=mu, rolling_friction=mu)
    w.add_segment("left", 0.0, 0.0, 0.0, top, friction=mu, rolling_friction=mu)
    w.add_segment("right", g.width, 0.0, g.width, top, friction=mu, rolling_friction=mu)
    if lid_height is not None:
        w.add_segment("lid", 0.0, lid_height, g.width, lid_height, friction=0.0, rolling_friction=0.0)
    w.add_pipe("pipe", g.pipe_x, g.pipe_z, g.pipe_radius, opening_width=0.0)
    return w


def _domain(cfg: SceneConfig):
    g = cfg.geometry
    return (-0.05 * g.width, 1.05 * g.width, -0.05 * g.height, 2.1 * g.height)


def generate_bed(cfg: SceneConfig, progress=None):
    """Generate and equilibrate the bed; return ``(simulation, report)``."""
    g, pc, bc = cfg.geometry, cfg.particles, cfg.bed
    rmin, rmax = pc.radius_range
    d_mean = pc.mean_diameter
    if d_mean * 10 > min(g.width, g.height):
        raise ConfigError("particles.particle_scale", pc.particle_scale,
                          f"a scale whose mean diameter ({d_mean:.3g} m) fits the box at least 10 times")
    rng = np.random.default_rng(bc.seed)
    if pc.layers:
        layers = ground_layers(cfg)
        d_max = max(L["mean_diameter"] for L in layers)
        if d_max * 10 > min(g.width, g.height):
            raise ConfigError("particles.layers", [L["name"] for L in layers],
                              f"layers whose mean diameters (largest {d_max:.3g} m) fit the box at least 10 times")
        fill_h = g.height + bc.fill_margin * layers[-1]["mean_diameter"]
        x, z, r, rho, lay, shrink = _layered_fill(cfg, rng, fill_h)
    else:
        fill_h = g.height + bc.fill_margin * d_mean
        fill_area = g.width * fill_h - math.pi * g.pipe_radius ** 2
        r = _draw_radii(rng, (1.0 - bc.porosity) * fill_area, rmin, rmax)
        x, z, pitch = _lattice_sites(r.size, g.width, fill_h, g.pipe_x, g.pipe_z, g.pipe_radius, rng)
        shrink = 0.98 * pitch / (2.0 * rmax)
    t0 = time.perf_counter()
    report = {"n_initial": int(r.size), "method": "frictionless radius expansion, then deposition"}

    # 1-2: frictionless compaction under a lid.
    mats = scene_materials(cfg)
    if pc.layers:  # per-disk density and ground layer (and material, one per layer if they differ)
        particles = Particles.create(x, z, r * shrink, 1.0, layer=lay,
                                     material=lay if mats.n > 1 else None)
        particles.m *= rho
        particles.inertia *= rho
    else:
        particles = Particles.create(x, z, r * shrink, pc.density)
    smooth = _frictionless(mats) if mats.n > 1 else dataclasses.replace(cfg.contact, friction=0.0, rolling_friction=0.0)
    sim = Simulation(particles, _walls(cfg, lid_height=fill_h), smooth,
                     timestep_safety=cfg.dem.timestep_safety, gravity=(0.0, 0.0),
                     local_damping=bc.local_damping, skin=cfg.dem.skin_factor * 0.5 * (rmin + rmax),
                     domain=_domain(cfg))
    alive_porosity = lambda sm: interior_porosity(  # noqa: E731
        sm.p.x[sm.p.alive], sm.p.z[sm.p.alive], sm.p.r[sm.p.alive], cfg, top=fill_h)
    # The step count is not known in advance (each stage runs to equilibrium): the bar
    # counts steps and shows the stage and its unbalanced-force ratio.
    with bar_(desc="bed") as bar:
        expand_and_compact(sim, shrink, alive_porosity, bc, report, progress, bar)
        sim, n_cut, ratio = _deposit(sim, cfg, bar)
    return _finish(sim, cfg, report, t0, n_cut, ratio)


def _deposit(sim: Simulation, cfg: SceneConfig, bar):
    """Deposit the compacted disks under gravity, level the surface, equilibrate again;
    returns the new simulation, the number of disks cut by levelling and the final
    unbalanced-force ratio."""
    g, pc, bc = cfg.geometry, cfg.particles, cfg.bed
    rmin, rmax = pc.radius_range

    # 3: deposition with the real contact model and gravity, lid removed.
    p = sim.p
    a = p.alive
    particles = Particles.create(p.x[a], p.z[a], p.r[a], pc.density, ids=np.arange(int(a.sum())))
    if pc.layers:  # keep each disk's own density and ground layer
        particles.m[:], particles.inertia[:], particles.layer[:] = p.m[a], p.inertia[a], p.layer[a]
        particles.material[:] = p.material[a]
    mats = scene_materials(cfg)
    sim = Simulation(particles, _walls(cfg), mats if mats.n > 1 else cfg.contact, timestep_safety=cfg.dem.timestep_safety,
                     local_damping=bc.local_damping, skin=cfg.dem.skin_factor * 0.5 * (rmin + rmax),
                     domain=_domain(cfg))
    _relax(sim, bc.ratio_tolerance, bc.max_steps, 1000, "deposition", bar)
    # 4: level the surface and equilibrate again.
    n_cut = sim.delete(sim.p.z > g.height)
    ratio = _relax(sim, bc.ratio_tolerance, bc.max_steps, 1000, "levelled bed", bar)
    return sim, n_cut, ratio


def _finish(sim: Simulation, cfg: SceneConfig, report: dict, t0: float, n_cut: int, ratio: float):
    g, bc = cfg.geometry, cfg.bed
    report["n_deleted_by_levelling"] = n_cut
    report["unbalanced_force_ratio"] = ratio
    report["steps_total"] = int(sim.step)
    report["wall_seconds"] = time.perf_counter() - t0
    if ratio >= bc.ratio_tolerance:
        raise GenerationError(
            f"bed did not reach equilibrium: mean unbalanced-force ratio {ratio:.3g} after "
            f"{bc.max_steps} steps (bed.ratio_tolerance = {bc.ratio_tolerance:g}); nothing written")
    a = sim.p.alive
    n_final = interior_porosity(sim.p.x[a], sim.p.z[a], sim.p.r[a], cfg)
    report["porosity"] = n_final
    if abs(n_final - bc.porosity) > bc.porosity_tolerance:
        raise GenerationError(
            f"bed porosity {n_final:.4f} in the interior misses the target {bc.porosity} +- "
            f"{bc.porosity_tolerance} (bed.porosity); nothing written")
    if cfg.particles.layers:
        # The ground layers stay in Particles.layer; where their interfaces ended up.
        report["layer_interfaces_config"] = [L["z_top"] for L in ground_layers(cfg)[:-1]]
        report["layer_interfaces_measured"] = layer_interfaces(sim.p.x[a], sim.p.z[a], sim.p.r[a],
                                                               sim.p.layer[a], cfg)
    else:
        # Colour layers by height, for pictures only.
        sim.p.layer[:] = np.clip((sim.p.z / g.height * bc.n_layers).astype(int), 0, bc.n_layers - 1)
    sim.p.x0[:] = sim.p.x
    sim.p.z0[:] = sim.p.z
    return sim, report


def bed_profiles(sim: Simulation, cfg: SceneConfig, dz=None):
    """Porosity, coordination number and vertical stress against height (horizontal means)."""
    g = cfg.geometry
    p = sim.p
    a = p.alive
    d_mean = cfg.particles.mean_diameter
    margin = cfg.bed.interior_margin * d_mean
    dz = max(0.1, 4 * d_mean) if dz is None else dz
    edges = np.arange(0.0, g.height + 1e-9, dz)
    centres = 0.5 * (edges[1:] + edges[:-1])
    res = 0.1 * float(p.r[a].min())
    solid = solid_raster(p.x[a], p.z[a], p.r[a], (0.0, g.width, 0.0, g.height), res)
    nzp, nxp = solid.shape
    X = (np.arange(nxp) + 0.5) * res
    Z = (np.arange(nzp) + 0.5) * res
    away = (X[None, :] > margin) & (X[None, :] < g.width - margin) & \
        (np.hypot(X[None, :] - g.pipe_x, Z[:, None] - g.pipe_z) > g.pipe_radius + margin)
    por = np.full(centres.size, np.nan)
    for k in range(centres.size):
        rows = (Z >= edges[k]) & (Z < edges[k + 1])
        sel = away[rows]
        if sel.any():
            por[k] = 1.0 - solid[rows][sel].mean()
    c = sim.contacts()
    counts = np.zeros(len(p))
    np.add.at(counts, c.i, 1)
    np.add.at(counts, c.j, 1)
    np.add.at(counts, c.wall_p, 1)
    coord = np.full(centres.size, np.nan)
    for k in range(centres.size):
        sel = a & (p.z >= edges[k]) & (p.z < edges[k + 1])
        if sel.any():
            coord[k] = counts[sel].mean()
    field = stress_grid(c.cx, c.cz, c.fx, c.fz, c.lx, c.lz, (0.0, g.width, 0.0, g.height),
                        cfg.bed.stress_cell)
    return {"z": centres, "porosity": por, "coordination": coord, "stress_field": field,
            "mean_coordination": float(coordination_number(c.i, c.j, len(p), alive=a, wall_p=c.wall_p))}


def stress_rows(field, cfg: SceneConfig, x_exclusion=None):
    """Horizontal mean of szz in each row of cells, leaving out cells within one cell of
    the side walls and cells within ``x_exclusion`` (m, default one pipe diameter) of the
    pipe axis below its crown plus ``x_exclusion``."""
    g = cfg.geometry
    x_exclusion = g.pipe_diameter if x_exclusion is None else x_exclusion
    X, Z = np.meshgrid(field.x, field.z)
    cell = field.grid.dx
    keep = (X > cell) & (X < g.width - cell) & ~((np.abs(X - g.pipe_x) < x_exclusion)
                                                 & (Z < g.crown + x_exclusion))
    n = keep.sum(axis=1)
    mean = np.where(n > 0, np.nansum(np.where(keep, field.szz, 0.0), axis=1) / np.maximum(n, 1), np.nan)
    return field.z, mean


def overburden(z, z_por, porosity, density, top, g=9.81):
    """Vertical stress from the weight above height ``z``: integral of rho_s (1 - n) g
    (``density`` a number, or a function of height for a layered ground)."""
    zz = np.linspace(0.0, top, 2001)
    n = np.interp(zz, z_por, np.nan_to_num(porosity, nan=float(np.nanmean(porosity))))
    w = (density(zz) if callable(density) else density) * (1.0 - n) * g
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(zz))])
    above = cum[-1] - cum
    return np.interp(z, zz, above)


def surface_height(sim: Simulation, cfg: SceneConfig, bin_width=None):
    """Mean top of the particle surface (m)."""
    from ..measure import surface_profile
    p = sim.p
    a = p.alive
    bw = 2 * cfg.particles.mean_diameter if bin_width is None else bin_width
    _, h = surface_profile(p.x, p.z, p.r, x_range=(0.0, cfg.geometry.width), bin_width=bw, alive=a)
    return float(np.nanmean(h))


def write_bed(path, sim: Simulation, cfg: SceneConfig, report: dict, raw_config: dict | None = None,
              contact_record: dict | None = None):
    """Write the bed artefact: particles, full engine state, profiles, report, provenance.

    ``contact_record`` (``leakdem.scenes.calibration.effective_config``): where the contact
    micro-parameters came from, stored as ``contact_json``; the effective contact section
    is also in ``config_json``."""
    prof = bed_profiles(sim, cfg)
    z_rows, szz_rows = stress_rows(prof["stress_field"], cfg)
    top = surface_height(sim, cfg)
    density = cfg.particles.density
    if cfg.particles.layers:  # the density of the layer at each height
        bands = ground_layers(cfg)
        density = lambda zz: np.select([zz <= L["z_top"] for L in bands],  # noqa: E731
                                       [L["density"] for L in bands], bands[-1]["density"])
    ov = overburden(z_rows, prof["z"], prof["porosity"], density, top)
    p = sim.p
    a = p.alive
    with atomic_h5(path) as f:
        f.attrs["kind"] = KIND
        for k, v in provenance(raw_config if raw_config is not None else cfg.to_dict(), cfg.bed.seed).items():
            f.attrs[k] = v
        f.attrs["particle_scale"] = cfg.particles.particle_scale
        f.attrs["contact_json"] = json.dumps(contact_record if contact_record is not None else
                                             {"source": cfg.contact.source, "friction": cfg.contact.friction,
                                              "rolling_friction": cfg.contact.rolling_friction,
                                              "stiffness_ratio": cfg.contact.stiffness_ratio}, sort_keys=True)
        if cfg.particles.layers:  # each layer's grains, band and the contact model it uses
            f.attrs["layers_json"] = json.dumps(ground_layers(cfg), sort_keys=True)
        f.attrs["dt"] = sim.dt
        f.attrs["dt_critical"] = sim.dt_critical
        rep = f.create_group("report")
        for k, v in report.items():
            rep.attrs[k] = v
        rep.attrs["surface_height"] = top
        rep.attrs["mean_coordination"] = prof["mean_coordination"]
        g = f.create_group("particles")
        write_dataset(g, "x", p.x[a], "m", "centre")
        write_dataset(g, "z", p.z[a], "m", "centre (height above the model bottom)")
        write_dataset(g, "r", p.r[a], "m", "radius")
        write_dataset(g, "mass", p.m[a], "kg", "mass per metre of thickness")
        write_dataset(g, "id", p.ids[a], "1", "persistent particle id")
        if cfg.particles.layers:
            write_dataset(g, "layer", p.layer[a], "1", "ground layer (index into layers_json, 0 = bottom)")
        else:
            write_dataset(g, "layer", p.layer[a], "1", "colour layer for pictures")
        pr = f.create_group("profiles")
        write_dataset(pr, "z", prof["z"], "m", "slab centre height")
        write_dataset(pr, "porosity", prof["porosity"], "1", "2D porosity, interior")
        write_dataset(pr, "coordination", prof["coordination"], "1", "contacts per particle")
        write_dataset(pr, "stress_z", z_rows, "m", "cell-row centre height")
        write_dataset(pr, "szz_mean", szz_rows, "Pa", "horizontal mean vertical stress (compression +)")
        write_dataset(pr, "overburden", ov, "Pa", "integral of rho_s (1 - n) g over the height above")
        sf = f.create_group("stress_field")
        field = prof["stress_field"]
        write_dataset(sf, "x", field.x, "m", "cell centres")
        write_dataset(sf, "z", field.z, "m", "cell centres")
        write_dataset(sf, "szz", field.szz, "Pa", "vertical stress, Love-Weber, compression +")
        write_dataset(sf, "sxx", field.sxx, "Pa", "horizontal stress")
        sim.write_state(f.create_group("state"))


def load_bed_state(path, expect_scale: float | None = None) -> Simulation:
    """The equilibrated bed's engine state, checking it is a bed of the expected scale."""
    with open_artefact(path, KIND) as f:
        scale = float(f.attrs["particle_scale"])
        if expect_scale is not None and not math.isclose(scale, expect_scale, rel_tol=1e-12):
            raise ConfigError("bed artefact", str(path),
                              f"a bed of particle_scale {expect_scale} (this one is {scale})")
        return Simulation.read_state(f["state"])


__all__ = ["generate_bed", "write_bed", "load_bed_state", "interior_porosity", "GenerationError",
           "ContactModel", "ground_layers", "layer_interfaces", "scene_materials", "per_layer_contact"]
