"""The scene of the one-material bit-identity test (tests/dem/test_materials.py): 300
polydisperse disks with rolling resistance dropped into a walled box, 3000 steps (several
neighbour-list rebuilds). ``digest`` hashes the final state's bytes."""
import hashlib

import numpy as np

from leakdem.dem import ContactModel, Particles, Simulation, Walls

MODEL = ContactModel(e_star=5e6, friction=0.4, rolling_friction=0.2, normal_damping=0.3)
STEPS = 3000


def build(model=MODEL, material=None):
    rng = np.random.default_rng(7)
    n = 300
    r = rng.uniform(0.004, 0.006, n)
    gx, gz = np.meshgrid(np.arange(20) * 0.0125 + 0.00625, np.arange(15) * 0.0125 + 0.00625)
    x = gx.ravel()[:n] + rng.uniform(-5e-4, 5e-4, n)
    z = gz.ravel()[:n]
    p = Particles.create(x, z, r, 2000.0, vx=rng.uniform(-0.2, 0.2, n), vz=rng.uniform(-0.2, 0.2, n),
                         material=material) if material is not None else \
        Particles.create(x, z, r, 2000.0, vx=rng.uniform(-0.2, 0.2, n), vz=rng.uniform(-0.2, 0.2, n))
    w = Walls()
    w.add_segment("floor", 0.0, 0.0, 0.25, 0.0)
    w.add_segment("left", 0.0, 0.0, 0.0, 0.4)
    w.add_segment("right", 0.25, 0.0, 0.25, 0.4, friction=0.1, rolling_friction=0.0)
    return Simulation(p, w, model, timestep_safety=0.5, domain=(-0.1, 0.35, -0.1, 0.6))


def digest(sim) -> str:
    p = sim.p
    order = np.argsort(p.ids)
    h = hashlib.sha256()
    for a in (p.x, p.z, p.vx, p.vz, p.w):
        h.update(np.ascontiguousarray(a[order]).tobytes())
    return h.hexdigest()


if __name__ == "__main__":
    sim = build()
    sim.run(STEPS)
    print(sim.n_rebuilds, sim.dt, digest(sim))
