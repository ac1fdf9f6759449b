"""Direct shear (paper Figure 5, claim C1): Mohr-Coulomb strength of the model sand.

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
taken per normal stress, and the peaks are fitted with tau = c + sigma tan(phi).
"""
from __future__ import annotations

import copy
import dataclasses
import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from ..config import SceneConfig, section_from_dict
from ..dem import Particles, Simulation, Walls
from ..errors import ConfigError
from ..io import atomic_h5, provenance, write_dataset
from ..measure.porosity import porosity as raster_porosity
from .bed import _draw_radii, _relax, expand_and_compact

log = logging.getLogger(__name__)

KIND = "leakdem-shear"
UPPER = ("upper_left", "upper_right", "upper_lip", "top")


@dataclass(frozen=True)
class ShearConfig:
    """Direct-shear settings.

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
        for k in ("shear_velocity", "max_displacement", "servo_alpha", "servo_tolerance",
                  "shear_band_diameters"):
            if not getattr(self, k) > 0:
                raise ConfigError(f"shear.{k}", getattr(self, k), "a value > 0")

    @classmethod
    def from_dict(cls, data):
        obj = section_from_dict(cls, data, "shear")
        return dataclasses.replace(obj, normal_stresses=tuple(float(v) for v in obj.normal_stresses))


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


def _servo_gain(sim, sc, length, d):
    """PFC servo gain: a fraction ``alpha`` of the stress error is corrected per step."""
    n_contacts = max(1.0, length / d)
    kn_wall = 2.0 * sim.model.e_star
    return sc.servo_alpha / (kn_wall * n_contacts * sim.dt)


def run_shear_test(sample: Simulation, geom: dict, cfg: SceneConfig, sc: ShearConfig, sigma_n: float,
                   velocity: float | None = None, progress=None):
    """Consolidate a copy of ``sample`` at ``sigma_n`` (Pa) and shear it; return the record."""
    sim = copy.deepcopy(sample)
    sim.set_model(cfg.contact)
    d = cfg.particles.mean_diameter
    length = geom["length"]
    force = sigma_n * length
    gain = _servo_gain(sim, sc, length, d)
    sim.set_servo("top", force, direction=(0.0, -1.0), gain=gain, vmax=0.2)
    sim.set_local_damping(cfg.bed.local_damping)
    t0 = time.perf_counter()
    done = 0
    while done < sc.consolidation_steps:
        sim.run(1000)
        done += 1000
        f = sim.wall_force("top")[1]
        if abs(f / force - 1.0) < 0.2 * sc.servo_tolerance and sim.unbalanced_force_ratio() < 1e-4:
            break
    sim.set_local_damping(0.0)
    sim.run(2000)
    a = sim.p.alive
    m = 2.0 * d
    consolidated_porosity = raster_porosity(sim.p.x[a], sim.p.z[a], sim.p.r[a],
                                            (m, length - m, m, sim.wgeom[sim.walls.index("top"), 1] - m))
    v = sc.shear_velocity if velocity is None else velocity
    for name in UPPER:
        sim.set_wall_velocity(name, v, 0.0)
    umax = sc.max_displacement * length
    steps = int(math.ceil(umax / (v * sim.dt)))
    top = sim.walls.index("top")
    upper = [sim.walls.index(n) for n in UPPER]
    rec = {"u": [], "tau": [], "sigma": [], "top_z": []}
    x_top0 = sim.wgeom[top, 0]

    def sample_forces(s):
        fx = sum(s.wforce[i, 0] for i in upper)
        rec["u"].append(s.wgeom[top, 0] - x_top0)
        rec["tau"].append(-fx / length)
        rec["sigma"].append(s.wforce[top, 1] / length)
        rec["top_z"].append(s.wgeom[top, 1])

    sim.run(steps, observers=[(sc.record_every, sample_forces)])
    out = {k: np.asarray(v_) for k, v_ in rec.items()}
    tau = out["tau"]
    u = out["u"]
    ipk = int(np.argmax(tau))
    tail = u >= 0.8 * u[-1]
    sig = out["sigma"][len(u) // 10:]
    rho = cfg.particles.density
    out.update(
        sigma_n=sigma_n, velocity=v, peak=float(tau[ipk]), u_peak=float(u[ipk]),
        residual=float(tau[tail].mean()),
        sigma_mean=float(sig.mean()), sigma_max_dev=float(np.max(np.abs(sig / sigma_n - 1.0))),
        inertial_number=float(v / (sc.shear_band_diameters * d) * d / math.sqrt(sigma_n / rho)),
        wall_seconds=time.perf_counter() - t0, steps=int(sim.step), dt=sim.dt,
        porosity=consolidated_porosity,
        n_particles=sim.n_alive)
    log.info("shear at %.0f kPa: peak %.1f kPa at u = %.2f mm, residual %.1f kPa, I = %.1e, %.1f s",
             sigma_n / 1e3, out["peak"] / 1e3, 1e3 * out["u_peak"], out["residual"] / 1e3,
             out["inertial_number"], out["wall_seconds"])
    return out


def mohr_coulomb(sigma, tau):
    """Least-squares ``tau = c + sigma tan(phi)``: (phi in deg, c in Pa, R^2)."""
    sigma = np.asarray(sigma, float)
    tau = np.asarray(tau, float)
    slope, c = np.polyfit(sigma, tau, 1)
    pred = c + slope * sigma
    ss_res = float(np.sum((tau - pred) ** 2))
    ss_tot = float(np.sum((tau - tau.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return math.degrees(math.atan(slope)), float(c), r2


def run_direct_shear(cfg: SceneConfig, sc: ShearConfig, sample=None):
    """All normal stresses (plus the half-rate check); returns ``(tests, summary)``."""
    if sample is None:
        sample = make_sample(cfg, sc)
    sim, geom = sample
    tests = [run_shear_test(sim, geom, cfg, sc, s) for s in sc.normal_stresses]
    phi, c, r2 = mohr_coulomb([t["sigma_n"] for t in tests], [t["peak"] for t in tests])
    phi_res, c_res, r2_res = mohr_coulomb([t["sigma_n"] for t in tests], [t["residual"] for t in tests])
    summary = {"friction_angle_deg": phi, "cohesion_pa": c, "r2": r2,
               "residual_friction_angle_deg": phi_res, "residual_cohesion_pa": c_res,
               "sample_porosity": geom["porosity"], "box_length": geom["length"],
               "box_height": geom["height"], "n_particles": tests[0]["n_particles"],
               "max_inertial_number": max(t["inertial_number"] for t in tests),
               "max_servo_deviation": max(t["sigma_max_dev"] for t in tests)}
    if sc.rate_check:
        mid = sc.normal_stresses[len(sc.normal_stresses) // 2]
        ref = next(t for t in tests if t["sigma_n"] == mid)
        slow = run_shear_test(sim, geom, cfg, sc, mid, velocity=0.5 * sc.shear_velocity)
        summary["rate_check_sigma_n"] = mid
        summary["rate_check_peak_change"] = slow["peak"] / ref["peak"] - 1.0
        tests.append({**slow, "rate_check": True})
    return tests, summary


def write_shear(path, tests, summary, cfg: SceneConfig, sc: ShearConfig, raw_config=None):
    with atomic_h5(path) as f:
        f.attrs["kind"] = KIND
        conf = raw_config if raw_config is not None else {**cfg.to_dict(), "shear": dataclasses.asdict(sc)}
        for k, v in provenance(conf, cfg.bed.seed).items():
            f.attrs[k] = v
        f.attrs["particle_scale"] = cfg.particles.particle_scale
        s = f.create_group("summary")
        for k, v in summary.items():
            s.attrs[k] = v
        for k, t in enumerate(tests):
            g = f.create_group(f"tests/{k:02d}")
            for key in ("sigma_n", "velocity", "peak", "u_peak", "residual", "sigma_mean",
                        "sigma_max_dev", "inertial_number", "wall_seconds", "steps", "dt", "porosity"):
                g.attrs[key] = t[key]
            g.attrs["rate_check"] = bool(t.get("rate_check", False))
            write_dataset(g, "u", t["u"], "m", "shear displacement of the upper half")
            write_dataset(g, "tau", t["tau"], "Pa", "shear stress")
            write_dataset(g, "sigma", t["sigma"], "Pa", "normal stress on the top plate")
            write_dataset(g, "top_z", t["top_z"], "m", "top plate height (dilation)")
