"""Contact-network summaries: coordination number and kinetic energy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _checks as ck

__all__ = ["KineticEnergy", "contact_counts", "coordination_number", "kinetic_energy"]


class KineticEnergy(NamedTuple):
    """Kinetic energy per metre run (J/m).

    Attributes
    ----------
    total, translational, rotational : float
    """

    total: float
    translational: float
    rotational: float


def contact_counts(i, j, n_particles, *, wall_p=None, mask=None):
    """Number of contacts of each particle.

    Parameters
    ----------
    i, j : array_like of int, shape (nc,)
        Particle indices of particle-particle contacts.
    n_particles : int
        Number of particles.
    wall_p : array_like of int, optional
        Particle index of each wall contact (counted once for that particle).
    mask : ndarray of bool, shape (nc,), optional
        Particle-particle contacts to count (e.g. ``fn > 0``).

    Returns
    -------
    ndarray of int, shape (n_particles,)
    """
    npart = int(n_particles)
    if npart < 0 or npart != n_particles:
        raise ValueError(f"n_particles must be a non-negative integer; got {n_particles!r}")
    i = ck.as_1d("i", i, dtype=np.int64)
    j = ck.as_1d("j", j, dtype=np.int64, size=i.size)
    sel = ck.bool_mask("mask", mask, i.size)
    for nm, a in (("i", i), ("j", j)):
        if a.size and (a.min() < 0 or a.max() >= npart):
            raise ValueError(f"{nm} holds indices outside [0, {npart}); got range "
                             f"[{a.min()}, {a.max()}]")
    c = np.bincount(i[sel], minlength=npart) + np.bincount(j[sel], minlength=npart)
    if wall_p is not None:
        w = ck.as_1d("wall_p", wall_p, dtype=np.int64)
        if w.size and (w.min() < 0 or w.max() >= npart):
            raise ValueError(f"wall_p holds indices outside [0, {npart})")
        c = c + np.bincount(w, minlength=npart)
    return c


def coordination_number(i, j, n_particles, *, alive=None, wall_p=None, mask=None,
                        exclude_rattlers=False, min_contacts=2):
    """Mean number of contacts per alive particle, ``Z = sum(c_p) / N_p``.

    Each particle-particle contact counts for both its particles and each wall
    contact (if ``wall_p`` is given) for its particle, so without walls
    ``Z = 2 N_c / N_p``.

    Parameters
    ----------
    i, j : array_like of int
        Particle-particle contacts.
    n_particles : int
        Number of particles.
    alive : ndarray of bool, optional
        Particles still in the system; contacts touching removed particles are
        ignored.
    wall_p : array_like of int, optional
        Particle index of each wall contact.
    mask : ndarray of bool, optional
        Particle-particle contacts to count.
    exclude_rattlers : bool
        Remove rattlers (particles with fewer than ``min_contacts``) and their
        contacts repeatedly until none are left, then average over the rest
        (the "mechanical" coordination number).
    min_contacts : int
        Rattler threshold (>= 1), default 2.

    Returns
    -------
    float
        NaN if no particle is left.
    """
    npart = int(n_particles)
    i = ck.as_1d("i", i, dtype=np.int64)
    j = ck.as_1d("j", j, dtype=np.int64, size=i.size)
    alive = ck.bool_mask("alive", alive, npart)
    sel = ck.bool_mask("mask", mask, i.size).copy()
    mc = int(min_contacts)
    if mc < 1 or mc != min_contacts:
        raise ValueError(f"min_contacts must be an integer >= 1; got {min_contacts!r}")
    w = None if wall_p is None else ck.as_1d("wall_p", wall_p, dtype=np.int64)
    keep = alive.copy()
    while True:
        csel = sel & keep[i] & keep[j]
        wsel = None if w is None else w[keep[w]]
        c = contact_counts(i[csel], j[csel], npart, wall_p=wsel)
        if not exclude_rattlers:
            break
        rattle = keep & (c < mc)
        if not rattle.any():
            break
        keep &= ~rattle
    n = int(keep.sum())
    return float(c[keep].sum() / n) if n else np.nan


def kinetic_energy(m, vx, vz, *, inertia=None, omega=None, alive=None):
    """Kinetic energy of the particles (J per metre run).

    Parameters
    ----------
    m : array_like, shape (np,)
        Masses per metre run (kg/m).
    vx, vz : array_like, shape (np,)
        Velocities (m/s).
    inertia : array_like, optional
        Moments of inertia per metre run (kg m^2 / m); with ``omega`` adds
        the rotational part.
    omega : array_like, optional
        Angular velocities (rad/s).
    alive : ndarray of bool, optional
        Particles to include.

    Returns
    -------
    KineticEnergy
    """
    m = ck.as_1d("m", m)
    vx = ck.as_1d("vx", vx, size=m.size)
    vz = ck.as_1d("vz", vz, size=m.size)
    sel = ck.bool_mask("alive", alive, m.size)
    et = float(0.5 * np.sum((m * (vx * vx + vz * vz))[sel]))
    er = 0.0
    if (inertia is None) != (omega is None):
        raise ValueError("inertia and omega must be given together; got only one")
    if inertia is not None:
        I = ck.as_1d("inertia", inertia, size=m.size)
        w = ck.as_1d("omega", omega, size=m.size)
        er = float(0.5 * np.sum((I * w * w)[sel]))
    return KineticEnergy(et + er, et, er)
