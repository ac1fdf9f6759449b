"""A simulation's complete state on disk: the checkpoint's layout, its units, and the
writer and reader (``Simulation.save_checkpoint`` / ``load_checkpoint`` call these).

The file holds every array the kernels touch, so a run loaded from it continues
bit-identically to one that never stopped. ``cls`` below is the ``Simulation`` class
(passed in, so this module does not import the engine's facade).
"""
from __future__ import annotations

import os

import h5py
import numpy as np

from ..errors import ConfigError
from ..io import atomic_h5
from . import kernels
from .model import ContactModel, Materials, Particles, Walls

CHECKPOINT_FORMAT = "leakdem-dem-checkpoint-1"
# Units of every dataset ``write_state`` writes (the ``units`` attribute; ``1`` =
# dimensionless, indices and flags included). Quantities are per metre of thickness
# (plane strain, t = 1 m). A multi-column array lists its columns' units in order.
STATE_UNITS = {
    "particles": {
        "x": "m", "z": "m", "vx": "m/s", "vz": "m/s", "w": "rad/s", "r": "m", "m": "kg/m",
        "inertia": "kg m^2/m", "ids": "1", "alive": "1", "ext_fx": "N/m", "ext_fz": "N/m",
        "x0": "m", "z0": "m", "layer": "1", "fx": "N/m", "fz": "N/m", "tq": "N m/m",
        "xref": "m", "zref": "m", "removed_step": "1", "status": "1", "motion": "1", "material": "1",
    },
    "engine": {
        "nb_start": "1", "nb_j": "1",
        "hist": "N/m, N m/m (shear force, rolling moment)",
        "out": "N/m, N/m, N m/m, N m/m (fx, fz on the second body; torque on the first, on the second)",
        "rv_start": "1", "rv_k": "1", "ws_start": "1", "ws_p": "1", "ws_wall": "1",
        "ws_hist": "N/m, N m/m (shear force, rolling moment)",
        "ws_out": "N/m, N/m, N m/m (fx, fz, torque on the particle)",
        "wkind": "1",
        "wgeom": "m, rad (segment: x0, z0, x1, z1 in m; arc: xc, zc, radius in m, theta0, span in rad)",
        "wvel": "m/s", "wmu": "1", "wmur": "1", "wforce": "N/m",
        "wdisp": "m", "servo_target": "N/m", "servo_dir": "1", "servo_gain": "(m/s)/(N/m)",
        "servo_vmax": "m/s", "pipe": "m (xc, zc, radius)", "domain": "m (x0, x1, z0, z1)",
        "flags": "1",
    },
    "removed": {"id": "1", "step": "1", "time": "s", "mass": "kg/m", "x": "m", "z": "m", "kind": "1"},
}

STATE_ARRAYS = ("nb_start", "nb_j", "hist", "out", "rv_start", "rv_k", "ws_start", "ws_p",
                 "ws_wall", "ws_hist", "ws_out", "wkind", "wgeom", "wvel", "wmu", "wmur",
                 "wforce", "wdisp", "servo_target", "servo_dir", "servo_gain", "servo_vmax",
                 "pipe", "domain", "flags")
STATE_SCALARS = ("step", "time", "clock_step", "clock_time", "dt", "dt_critical", "skin", "local_damping",
                  "max_overlap_ratio", "timestep_safety", "rmax", "n_rebuilds",
                  "energy_check_interval", "particle_steps", "next_id")

def save_checkpoint(sim, path, attrs: dict | None = None) -> None:
    """Write the complete state to HDF5 (atomically: temp file then rename).

    The file holds every array the kernels touch, so a run loaded from it continues
    bit-identically to one that never stopped.
    """
    with atomic_h5(path) as f:
        f.attrs["format"] = CHECKPOINT_FORMAT
        for k, v in (attrs or {}).items():
            f.attrs[k] = v
        write_state(sim, f.create_group("state"))

def write_state(sim, group) -> None:
    """Store the complete state in HDF5 group ``group``; every dataset carries a
    ``units`` attribute (``STATE_UNITS``; per metre of thickness, the model is 2D)."""
    g = group.create_group("particles")
    for name in Particles.FIELDS:
        g.create_dataset(name, data=getattr(sim.p, name)).attrs["units"] = STATE_UNITS["particles"][name]
    s = group.create_group("engine")
    for name in STATE_ARRAYS:
        s.create_dataset(name, data=getattr(sim, name)).attrs["units"] = STATE_UNITS["engine"][name]
    for name in STATE_SCALARS:
        s.attrs[name] = getattr(sim, name)
    s.attrs["gravity"] = sim.gravity
    s.attrs["lists_valid"] = sim._lists_valid
    m = group.create_group("model")
    for k, v in sim.model.__dict__.items():
        m.attrs[k] = v
    # Every material's model and the explicit interfaces (``model`` is material 0's).
    mg = group.create_group("materials")
    mg.attrs["mixing"] = sim.materials.mixing
    for name, mod in [(str(i), mod) for i, mod in enumerate(sim.materials.models)] + \
            [(f"{i}-{j}", mod) for (i, j), mod in sim.materials.interfaces.items() if i < j]:
        g_ = mg.create_group(name)
        for k, v in mod.__dict__.items():
            g_.attrs[k] = v
    w = group.create_group("walls")
    w.attrs["names"] = np.array(sim.walls.names, dtype="S")
    w.attrs["pipe"] = sim.walls.pipe if sim.walls.pipe is not None else ()
    r = group.create_group("removed")
    for k, v in sim.removed.items():
        r.create_dataset(k, data=np.asarray(v, float if k in ("time", "mass", "x", "z") else np.int64)
                         ).attrs["units"] = STATE_UNITS["removed"][k]

def load_checkpoint(cls, path):
    """Rebuild a ``Simulation`` exactly as it was saved."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ConfigError("checkpoint", os.fspath(path), f"a readable HDF5 checkpoint ({exc})") from None
    with f:
        if f.attrs.get("format") != CHECKPOINT_FORMAT or "state" not in f:
            raise ConfigError("checkpoint", os.fspath(path), f"a file of format {CHECKPOINT_FORMAT}")
        return read_state(cls, f["state"])

def read_state(cls, group):
    """Rebuild a ``Simulation`` from a group written by ``write_state``."""
    gp = group["particles"]
    n = gp["x"].shape[0]
    p = Particles(**{name: gp[name][()] if name in gp else
                     np.full(n, Particles.LATER_FIELDS[name][1], Particles.LATER_FIELDS[name][0])
                     for name in Particles.FIELDS})
    p.motion[p.motion == 1] = kernels.AWAKE  # older files: 1 was a sleeping body
    def _model(g):
        return ContactModel(**{k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()})
    model = _model(group["model"])
    if "materials" in group:  # older files: one material
        mg = group["materials"]
        names = list(mg)
        model = Materials(tuple(_model(mg[str(i)]) for i in range(sum("-" not in k for k in names))),
                          {tuple(int(v) for v in k.split("-")): _model(mg[k]) for k in names if "-" in k},
                          str(mg.attrs["mixing"]))
    walls = Walls()
    walls.names = [n.decode() for n in group["walls"].attrs["names"]]
    pipe = group["walls"].attrs["pipe"]
    walls.pipe = tuple(float(v) for v in pipe) if len(pipe) else None
    sim = cls.__new__(cls)
    sim.p, sim.walls = p, walls
    sim._set_materials(model)
    s = group["engine"]
    for name in STATE_ARRAYS:
        setattr(sim, name, s[name][()])
    for name in STATE_SCALARS:
        if name in ("clock_step", "clock_time", "particle_steps", "next_id") and name not in s.attrs:
            continue  # older files: the clock starts at the saved step
        v = s.attrs[name]
        setattr(sim, name, v.item() if hasattr(v, "item") else v)
    if "clock_step" not in s.attrs:
        sim.clock_step, sim.clock_time = sim.step, sim.time
    sim.step = int(sim.step)
    sim.clock_step = int(sim.clock_step)
    sim.n_rebuilds = int(sim.n_rebuilds)
    sim.particle_steps = int(getattr(sim, "particle_steps", 0))
    sim.energy_check_interval = int(sim.energy_check_interval)
    sim.gravity = tuple(float(v) for v in s.attrs["gravity"])
    sim._lists_valid = bool(s.attrs["lists_valid"])
    sim._new_still_bookkeeping()
    walls.kind = sim.wkind.tolist()
    walls.geom = sim.wgeom.tolist()
    walls.vel = sim.wvel.tolist()
    walls.mu = sim.wmu.tolist()
    walls.mu_r = sim.wmur.tolist()
    sim.removed = {k: group["removed"][k][()].tolist() for k in group["removed"]}
    if "next_id" not in s.attrs:  # older files: above every id alive or logged
        sim.next_id = max([int(p.ids.max()) if len(p) else -1]
                          + [int(i) for i in sim.removed.get("id", [])]) + 1
    sim.next_id = int(sim.next_id)
    return sim
