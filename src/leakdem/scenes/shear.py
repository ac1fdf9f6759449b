"""Direct shear (paper Figure 5, claim C1): the scene - the box, the sample, one test.

The box is ``length_diameters`` x ``height_diameters`` mean diameters. The lower half
(bottom plate and two side walls) is fixed; the upper half (two side walls and the top
plate) moves horizontally at ``shear_velocity``. The top plate is servo-controlled to
the normal stress. Two horizontal lips close the gaps that open at the shear plane as the
halves slide (one fixed to each half). Side walls are smooth, top and bottom plates take
the particles' friction, so the sample is sheared through its interior.

One sample is made by frictionless radius expansion to the bed's porosity (the bed's
method), then, for each normal stress, a copy is consolidated under the servo with the
Table 2 contact model and sheared with local damping off (the leakage-stage physics).
Shear stress is the horizontal reaction of the particles on the upper half divided by the
box length; the peak and a residual (mean over the last 20 % of the displacement) are
taken per normal stress, and the peaks are fitted with tau = c + sigma tan(phi)
(``leakdem.scenes.mohr_coulomb``).

The normal stress is held by PFC's proportional servo with an integral loop around it
(see ``run_shear_test``); its deviation is measured on the instantaneous plate stress
after the first 10 % of the displacement. The inertial number is
``I = gamma_dot d / sqrt(sigma / rho_s)`` with ``gamma_dot = v / (shear_band_diameters d)``.

Entry points: ``make_sample``, ``run_shear_test`` (one test), ``run_stress`` (one stress:
the workflow's per-stress job), ``run_direct_shear`` (every stress + the half-rate
check). Elsewhere: the settings are ``leakdem.config.ShearConfig``; the fit and the
combination of per-stress artefacts ``leakdem.scenes.mohr_coulomb``; the calibration of
the contact micro-parameters ``leakdem.scenes.calibration``; the artefacts' layout
``leakdem.artefacts.shear``; the ``shear`` subcommand ``leakdem.cli.shear``.
With the Table 2 coefficients (mu = mu_r = 0.3) this box gives about 34.7 deg at the
paper's size and 35.5 deg at particle_scale 3; at scale 3, mu = 0.1865 (mu_r = 0.3) gives
29.7 deg, within 1 deg of the paper's simulated 30.65 (3 trials).
"""
from __future__ import annotations

import copy
import dataclasses
import logging
import math
import time

import numpy as np

from ..config import SceneConfig, ShearConfig
from ..dem import Particles, Simulation, Walls
from ..errors import ConfigError
from ..measure.porosity import porosity as raster_porosity
from ..progress import bar as progress_bar
from .bed import _draw_radii, expand_and_compact, stop_poll
from .mohr_coulomb import summarize

log = logging.getLogger(__name__)

UPPER = ("upper_left", "upper_right", "upper_lip", "top")

# The integral loop around the kernel's proportional servo: the target is corrected every
# SERVO_UPDATE_STEPS steps by SERVO_INTEGRAL_GAIN x the mean shortfall over them.
SERVO_UPDATE_STEPS = 5

SERVO_INTEGRAL_GAIN = 0.5


def _box_walls(length, height, umax, model_mu, model_mur):
    half = 0.5 * height
    lip = umax + 0.05 * length
    w = Walls()
    w.add_segment("bottom", 0.0, 0.0, length, 0.0)
    w.add_segment("lower_left", 0.0, 0.0, 0.0, half, friction=0.0, rolling_friction=0.0)
    w.add_segment("lower_right", length, 0.0, length, half, friction=0.0, rolling_friction=0.0)
    w.add_segment("lower_lip", length, half, length + lip, half, friction=0.0, rolling_friction=0.0)
    w.add_segment("upper_left", 0.0, half, 0.0, 1.6 * height, friction=0.0, rolling_friction=0.0)
    w.add_segment("upper_right", length, half, length, 1.6 * height, friction=0.0, rolling_friction=0.0)
    w.add_segment("upper_lip", -lip, half, 0.0, half, friction=0.0, rolling_friction=0.0)
    w.add_segment("top", 0.0, height, length, height)
    return w


def make_sample(cfg: SceneConfig, sc: ShearConfig):
    """A frictionless-compacted sample in the shear box at the bed's target porosity."""
    pc, bc = cfg.particles, cfg.bed
    rmin, rmax = pc.radius_range
    d = pc.mean_diameter
    length, height = sc.length_diameters * d, sc.height_diameters * d
    umax = sc.max_displacement * length
    rng = np.random.default_rng(bc.seed)
    r = _draw_radii(rng, (1.0 - bc.porosity) * length * height, rmin, rmax)
    n = r.size
    nx = int(math.ceil(math.sqrt(n * length / height)))
    nz = int(math.ceil(n / nx))
    while nx * nz < n:
        nz += 1
    gx, gz = np.meshgrid((np.arange(nx) + 0.5) * length / nx, (np.arange(nz) + 0.5) * height / nz)
    idx = np.sort(rng.choice(nx * nz, n, replace=False))
    x, z = gx.ravel()[idx], gz.ravel()[idx]
    shrink = 0.98 * min(length / nx, height / nz) / (2.0 * rmax)
    smooth = dataclasses.replace(cfg.contact, friction=0.0, rolling_friction=0.0)
    walls = _box_walls(length, height, umax, 0.0, 0.0)
    sim = Simulation(Particles.create(x, z, r * shrink, pc.density), walls, smooth,
                     timestep_safety=cfg.dem.timestep_safety, gravity=(0.0, 0.0),
                     local_damping=bc.local_damping, skin=cfg.dem.skin_factor * 0.5 * (rmin + rmax),
                     domain=(-length, 2.0 * length, -height, 2.5 * height))
    margin = 2.0 * d

    def porosity_of(s):
        a = s.p.alive
        return raster_porosity(s.p.x[a], s.p.z[a], s.p.r[a], (margin, length - margin, margin, height - margin))

    report = {}
    expand_and_compact(sim, shrink, porosity_of, bc, report)
    report["porosity"] = porosity_of(sim)
    return sim, {"length": length, "height": height, **report}


def _servo_gain(sim, sc, length, d, force):
    """PFC servo gain: a fraction ``alpha`` of the stress error is corrected per step
    (estimated with one wall contact per mean diameter of plate, each carrying its share
    of ``force``, with the contact law's own stiffness: 2 E* for the linear law).

    The contact dashpots answer a change of plate speed at once, so the loop goes
    unstable near alpha = 1 (measured: 1.0 oscillates, 0.5 is stable)."""
    n_contacts = max(1.0, length / d)
    kn_wall = sim.materials.wall_normal_stiffness(0.5 * d, force / n_contacts)  # the stiffest material's
    return sc.servo_alpha / (kn_wall * n_contacts * sim.dt)


def run_shear_test(sample: Simulation, geom: dict, cfg: SceneConfig, sc: ShearConfig, sigma_n: float,
                   velocity: float | None = None, progress=None):
    """Consolidate a copy of ``sample`` at ``sigma_n`` (Pa) and shear it; return the record.

    The top plate's servo is PFC's proportional one (the kernel's), wrapped here in an
    integral loop: the shear is run in chunks of ``record_every`` steps, and since the
    plate's speed each step is ``gain * (target - force)``, the mean force over a chunk is
    known exactly from the plate's displacement over it (``target - mean speed / gain``).
    The servo target is then raised by the chunk's shortfall. Without this loop a
    dilating sample holds the plate a steady ``dilation rate / gain`` above the target
    (about 1.3 % at the default gain and rate); with it the chunk means sit on target.
    """
    if not (isinstance(sigma_n, (int, float)) and math.isfinite(sigma_n) and sigma_n > 0):
        raise ConfigError("sigma_n", sigma_n, "a normal stress > 0 Pa")
    sim = copy.deepcopy(sample)
    sim.set_model(cfg.contact)
    d = cfg.particles.mean_diameter
    length = geom["length"]
    force = sigma_n * length
    gain = _servo_gain(sim, sc, length, d, force)
    vmax = 0.2
    sim.set_servo("top", force, direction=(0.0, -1.0), gain=gain, vmax=vmax)
    sim.set_local_damping(cfg.bed.local_damping)
    t0 = time.perf_counter()
    done = 0
    poll = stop_poll(sim, f"shear test at {sigma_n / 1e3:g} kPa")
    while done < sc.consolidation_steps:
        sim.run(1000, progress=poll)
        done += 1000
        f = sim.wall_force("top")[1]
        if abs(f / force - 1.0) < 0.2 * sc.servo_tolerance and sim.unbalanced_force_ratio() < 1e-4:
            break
    consolidation_steps = done
    sim.set_local_damping(0.0)
    sim.run(2000, progress=poll)
    a = sim.p.alive
    m = 2.0 * d
    top = sim.walls.index("top")
    consolidated_porosity = raster_porosity(sim.p.x[a], sim.p.z[a], sim.p.r[a],
                                            (m, length - m, m, sim.wgeom[top, 1] - m))
    v = sc.shear_velocity if velocity is None else velocity
    for name in UPPER:
        sim.set_wall_velocity(name, v, 0.0)
    umax = sc.max_displacement * length
    n_chunks = int(math.ceil(umax / (v * sim.dt) / sc.record_every))
    upper = [sim.walls.index(n) for n in UPPER]
    rec = {"u": [], "tau": [], "sigma": [], "sigma_chunk": [], "top_z": []}
    x_top0 = sim.wgeom[top, 0]
    target = force
    k_steps = sc.record_every
    n_sub = max(1, int(round(k_steps / SERVO_UPDATE_STEPS)))
    subs = [k_steps // n_sub + (1 if j < k_steps % n_sub else 0) for j in range(n_sub)]
    bar = progress_bar(total=n_chunks * k_steps, desc=f"shear {sigma_n / 1e3:g} kPa")
    for _ in range(n_chunks):
        bar.update(k_steps)
        f_sum = 0.0
        for ks in subs:
            z0 = sim.wgeom[top, 1]
            sim.run(ks, progress=poll)
            speed = -(sim.wgeom[top, 1] - z0) / (ks * sim.dt)  # along the servo direction
            f_sub = target - speed / gain
            f_sum += f_sub * ks
            if abs(speed) < 0.99 * vmax:  # the exact mean needs the unclamped servo
                target = min(1.5 * force, max(0.5 * force, target + SERVO_INTEGRAL_GAIN * (force - f_sub)))
                sim.set_servo("top", target, direction=(0.0, -1.0), gain=gain, vmax=vmax)
        fx = sum(sim.wforce[i, 0] for i in upper)
        rec["u"].append(sim.wgeom[top, 0] - x_top0)
        rec["tau"].append(-fx / length)
        rec["sigma"].append(sim.wforce[top, 1] / length)
        rec["sigma_chunk"].append(f_sum / k_steps / length)
        rec["top_z"].append(sim.wgeom[top, 1])
        if progress:
            progress(sim)
    bar.close()
    out = {k: np.asarray(v_) for k, v_ in rec.items()}
    tau = out["tau"]
    u = out["u"]
    ipk = int(np.argmax(tau))
    tail = u >= 0.8 * u[-1]
    after = u > 0.1 * u[-1]  # the servo is judged after the first 10 % of the displacement
    sig = out["sigma"][after]
    sig_c = out["sigma_chunk"][after]
    rho = cfg.particles.density
    out.update(
        sigma_n=float(sigma_n), velocity=float(v), peak=float(tau[ipk]), u_peak=float(u[ipk]),
        residual=float(tau[tail].mean()),
        peak_friction_angle_deg=math.degrees(math.atan(tau[ipk] / sigma_n)),
        sigma_mean=float(sig.mean()),
        sigma_max_dev=float(np.max(np.abs(sig / sigma_n - 1.0))),
        sigma_rms_dev=float(np.sqrt(np.mean((sig / sigma_n - 1.0) ** 2))),
        sigma_chunk_max_dev=float(np.max(np.abs(sig_c / sigma_n - 1.0))),
        inertial_number=float(v / (sc.shear_band_diameters * d) * d / math.sqrt(sigma_n / rho)),
        wall_seconds=time.perf_counter() - t0, steps=int(sim.step), dt=float(sim.dt),
        consolidation_steps=int(consolidation_steps), porosity=float(consolidated_porosity),
        n_particles=int(sim.n_alive), friction=float(cfg.contact.friction),
        rolling_friction=float(cfg.contact.rolling_friction))
    log.info("shear at %.0f kPa (mu %.3g, mu_r %.3g): peak %.1f kPa at u = %.2f mm, residual %.1f kPa, "
             "servo within %.2f %% (chunk means %.2f %%), I = %.1e, %.1f s",
             sigma_n / 1e3, cfg.contact.friction, cfg.contact.rolling_friction, out["peak"] / 1e3,
             1e3 * out["u_peak"], out["residual"] / 1e3, 100 * out["sigma_max_dev"],
             100 * out["sigma_chunk_max_dev"], out["inertial_number"], out["wall_seconds"])
    return out


def rate_check_stress(sc: ShearConfig) -> float:
    """The normal stress (Pa) sheared again at half the velocity: the middle one."""
    return float(sorted(sc.normal_stresses)[len(sc.normal_stresses) // 2])


def run_stress(cfg: SceneConfig, sc: ShearConfig, sigma_n: float, sample=None):
    """One normal stress (the workflow's job): its test, plus the half-rate test when
    ``sigma_n`` is the rate-check stress and ``shear.rate_check`` is on."""
    if not (isinstance(sigma_n, (int, float)) and math.isfinite(sigma_n) and sigma_n > 0):
        raise ConfigError("sigma_n", sigma_n, "a normal stress > 0 Pa")
    sim, geom = make_sample(cfg, sc) if sample is None else sample
    tests = [run_shear_test(sim, geom, cfg, sc, sigma_n)]
    if sc.rate_check and float(sigma_n) == rate_check_stress(sc):
        slow = run_shear_test(sim, geom, cfg, sc, sigma_n, velocity=0.5 * sc.shear_velocity)
        tests.append({**slow, "rate_check": True})
    return tests


def run_direct_shear(cfg: SceneConfig, sc: ShearConfig, sample=None, rate_check=None):
    """All normal stresses (plus the half-rate check); returns ``(tests, summary)``."""
    if sample is None:
        sample = make_sample(cfg, sc)
    sim, geom = sample
    tests = [run_shear_test(sim, geom, cfg, sc, s) for s in sc.normal_stresses]
    if sc.rate_check if rate_check is None else rate_check:
        mid = rate_check_stress(sc)
        slow = run_shear_test(sim, geom, cfg, sc, mid, velocity=0.5 * sc.shear_velocity)
        tests.append({**slow, "rate_check": True})
    return tests, summarize(tests, geom, sc)


__all__ = ["make_sample", "run_shear_test", "rate_check_stress", "run_stress", "run_direct_shear", "UPPER"]
