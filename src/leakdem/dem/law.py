"""Contact laws as numba kernels: one function per law, one shared composition.

A contact law is data: an integer code (``LINEAR``, ``HERTZ_MINDLIN``) and a row of
float coefficients (``ContactModel.coefficients()``, slots ``C_*``). The kernels, the
critical timestep and the shear servo all get a contact's stiffness from the same call,
``constants(law, coef, row, kind, ...)``, so they cannot drift apart.

Materials: the kernels take a coefficient *table*, one row per ordered pair of
materials (``Materials.table()``, ``n_mat * n_mat`` rows): a ball-ball contact of bodies
of materials ``i``, ``j`` reads row ``pair_row(n_mat, i, j) = i n_mat + j``, a ball-wall
contact row ``(i, i)``. The law code is one per scene.

Each law is one function of the contact's geometry and overlap,
``law(coef, row, kind, ra, rb, ma, mb, overlap) -> (fn_el, kn, ks, kr, cn, cs, rbar)``
(``coef[row]`` is the contact's coefficient row; indexed in place, not sliced, so the
kernels' inner loop makes no array view):
the elastic normal force, the tangent normal, shear and rolling stiffnesses, the normal
and shear dashpot coefficients and the rolling radius. ``compose`` then applies what all
laws share (composition order of LAMMPS granular): normal spring, normal dashpot,
Coulomb-limited incremental shear spring, shear dashpot, limited rolling moment (PFC
``rrlinear``), and the dashpot modes of PFC's ``dp_mode``. Adding a law is one function
here, one line in ``constants`` and one row in ``model.LAWS``.

``kind`` says what the contact is: ``PAIR`` (ball-ball), ``WALL`` (ball-facet: the wall
counts as flat, ``rbar = R``, ``m_c = m``), or ``EQUAL`` (the critical step's credit: a
neighbour equal to ``a``, ``rb = ra``, ``mb = ma``).

Sign conventions (2D, z up). For a contact between body ``a`` and body ``b`` the unit
normal ``n`` points from ``a`` to ``b`` and the tangent is ``t = (-n_z, n_x)``. Forces are
those acting on ``b`` (``a`` receives the opposite): ``F_b = fn * n + fs * t``; ``fn > 0``
pushes the bodies apart (compression positive). The rolling moment ``mr`` acts on ``b``
and ``-mr`` on ``a``. Forces are per metre of thickness (plane strain, t = 1 m).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

# Law codes (ContactModel.law_code).
LINEAR = 0
HERTZ_MINDLIN = 1

# Contact kinds.
PAIR = 0
WALL = 1
EQUAL = 2

# Dashpot modes exactly as PFC's linear model ``dp_mode``.
DASHPOT_FULL = 0  # full normal and shear dashpots (PFC default)
DASHPOT_NO_TENSION = 1  # total normal force never tensile
DASHPOT_SLIP_OFF = 2  # shear dashpot off while the contact slides
DASHPOT_NO_TENSION_SLIP_OFF = 3

# Slots of the coefficient row (ContactModel.coefficients()).
C_E_STAR = 0  # effective modulus E* (Pa)
C_KAPPA = 1  # kn / ks (linear)
C_BETA_N = 2  # critical damping ratio of the normal dashpot
C_BETA_S = 3  # critical damping ratio of the shear dashpot
C_MU = 4  # sliding friction of ball-ball contacts (walls carry their own)
C_MU_R = 5  # rolling friction of ball-ball contacts
C_DASHPOT = 6  # dashpot mode code, as a float
C_MINDLIN = 7  # Mindlin's ks / kn = 2 (1 - nu) / (2 - nu) (hertz_mindlin)
C_REF_OVERLAP = 8  # overlap / radius of the critical step's credit contacts
N_COEF = 9


@nb.njit(inline="always", cache=True)
def linear(coef, row, kind, ra, rb, ma, mb, overlap):
    """PFC ``linear`` (deformability method) with ``rrlinear`` rolling stiffness.

    ``kn = A E* / L`` with ``A = 2 min(Ra, Rb) t``, ``L = Ra + Rb`` (t = 1 m; wall:
    ``L = R``, so ``kn = 2 E*``; equal neighbour: ``kn = E*``); ``ks = kn / kappa``;
    ``kr = ks Rbar^2`` with ``Rbar = Ra Rb / (Ra + Rb)`` (wall: ``R``); dashpots
    ``c = 2 beta sqrt(m_c k)`` with the reduced mass ``m_c``. Stiffness does not depend
    on the overlap.
    """
    e_star = coef[row, C_E_STAR]
    kappa = coef[row, C_KAPPA]
    if kind == WALL:
        kn = 2.0 * e_star
        ks = kn / kappa
        rbar = ra
        kr = ks * ra * ra
        mc = ma
    elif kind == PAIR:
        kn = 2.0 * min(ra, rb) * e_star / (ra + rb)
        ks = kn / kappa
        rbar = ra * rb / (ra + rb)
        kr = ks * rbar * rbar
        mc = ma * mb / (ma + mb)
    else:  # EQUAL: A / L = 1 exactly
        kn = e_star
        ks = kn / kappa
        rbar = 0.5 * ra
        kr = ks * (rbar * rbar)
        mc = 0.5 * ma
    cn = 2.0 * coef[row, C_BETA_N] * np.sqrt(mc * kn)
    cs = 2.0 * coef[row, C_BETA_S] * np.sqrt(mc * ks)
    return kn * overlap, kn, ks, kr, cn, cs, rbar


@nb.njit(inline="always", cache=True)
def hertz_mindlin(coef, row, kind, ra, rb, ma, mb, overlap):
    """Hertz normal spring with Mindlin's no-slip shear stiffness, applied to the disks.

    The sphere (3D) Hertz law, as PFC2D's ``hertz`` model and most 2D codes use it:
    ``Fn = 4/3 E* sqrt(R*) delta^(3/2)``, tangent ``kn = dFn/ddelta = 2 E* a`` with
    ``a = sqrt(R* delta)``, ``R* = Ra Rb / (Ra + Rb)`` (wall: ``R``). Mindlin's tangential
    stiffness ``ks = 8 G* a`` for like grains, ``G* = G / (2 (2 - nu))``, i.e.
    ``ks = 2 (1 - nu) / (2 - nu) kn`` (slot ``C_MINDLIN``); the shear spring is
    incremental and Coulomb-capped as in the linear law. Rolling stiffness
    ``kr = ks R*^2``. Dashpots ``c = 2 beta sqrt(m_c k)`` on the tangent stiffnesses
    (Tsuji-type, ``c ~ delta^(1/4)``), which give a restitution independent of the impact
    velocity (``ContactModel.restitution``).
    """
    if kind == WALL:
        rstar = ra
        mc = ma
    else:
        rstar = ra * rb / (ra + rb)
        mc = ma * mb / (ma + mb)
    a = math.sqrt(rstar * overlap)
    kn = 2.0 * coef[row, C_E_STAR] * a
    ks = coef[row, C_MINDLIN] * kn
    kr = ks * rstar * rstar
    cn = 2.0 * coef[row, C_BETA_N] * math.sqrt(mc * kn)
    cs = 2.0 * coef[row, C_BETA_S] * math.sqrt(mc * ks)
    return (2.0 / 3.0) * kn * overlap, kn, ks, kr, cn, cs, rstar


@nb.njit(inline="always", cache=True)
def constants(law, coef, row, kind, ra, rb, ma, mb, overlap):
    """The law ``law``'s ``(fn_el, kn, ks, kr, cn, cs, rbar)`` at this contact, with the
    coefficients of table row ``row``."""
    if law == HERTZ_MINDLIN:
        return hertz_mindlin(coef, row, kind, ra, rb, ma, mb, overlap)
    return linear(coef, row, kind, ra, rb, ma, mb, overlap)


@nb.njit(inline="always", cache=True)
def compose(fn_el, vn, vs, dw, ks, kr, cn, cs, mu, mu_r, rbar_roll, fs_old, mr_old, dt,
            dashpot_mode):
    """One contact update from a law's elastic normal force, stiffnesses and dashpots.

    Parameters
    ----------
    fn_el : float
        Elastic normal force (N per metre of thickness), > 0 in compression.
    vn, vs : float
        Normal and shear components (m/s) of the velocity of ``b``'s contact point
        relative to ``a``'s; ``vn > 0`` separates.
    dw : float
        Relative angular velocity ``w_b - w_a`` (rad/s).
    ks, kr : float
        Tangent shear (N/m) and rolling (N m/rad) stiffness.
    cn, cs : float
        Normal and shear dashpot coefficients (N s/m).
    mu, mu_r : float
        Sliding and rolling friction coefficients (-).
    rbar_roll : float
        Rolling radius (m).
    fs_old, mr_old : float
        Elastic shear force (N) and rolling moment (N m) carried from the last step.
    dt : float
        Timestep (s).
    dashpot_mode : int
        One of the ``DASHPOT_*`` codes.

    Returns
    -------
    fn, fs, mr, fs_new, mr_new : float
        Total normal and shear force on ``b`` (N), rolling moment on ``b`` (N m), and
        the elastic shear force and rolling moment to carry to the next step.
    """
    # Incremental shear spring: the force opposes the relative shear displacement.
    fs_lin = fs_old - ks * vs * dt
    fs_max = mu * fn_el
    sliding = False
    if abs(fs_lin) > fs_max:
        fs_lin = fs_max if fs_lin > 0.0 else -fs_max
        sliding = True
    fn_dash = -cn * vn
    if dashpot_mode == DASHPOT_NO_TENSION or dashpot_mode == DASHPOT_NO_TENSION_SLIP_OFF:
        if fn_el + fn_dash < 0.0:
            fn_dash = -fn_el
    fs_dash = -cs * vs
    if sliding and (dashpot_mode == DASHPOT_SLIP_OFF or dashpot_mode == DASHPOT_NO_TENSION_SLIP_OFF):
        fs_dash = 0.0
    # Rolling resistance: incremental moment from the relative rotation, capped.
    mr = mr_old - kr * dw * dt
    mr_max = mu_r * rbar_roll * fn_el
    if abs(mr) > mr_max:
        mr = mr_max if mr > 0.0 else -mr_max
    return fn_el + fn_dash, fs_lin + fs_dash, mr, fs_lin, mr


@nb.njit(inline="always", cache=True)
def pair_row(n_mat, mat_a, mat_b):
    """Row of the coefficient table for a contact of materials ``mat_a``, ``mat_b``."""
    if n_mat == 1:
        return 0
    return mat_a * n_mat + mat_b


@nb.njit(cache=True)
def stiffness(law, table, rows, kind, ra, rb, ma, mb, overlap):
    """Arrays ``fn_el, kn, ks, kr`` of the law at many contacts of one kind, contact
    ``i`` with the coefficients of table row ``rows[i]`` (the critical step's and the
    servo's view of exactly what the kernels use)."""
    n = ra.shape[0]
    fn_el = np.empty(n)
    kn = np.empty(n)
    ks = np.empty(n)
    kr = np.empty(n)
    for i in range(n):
        f, a, b, c, _, _, _ = constants(law, table, rows[i], kind, ra[i], rb[i], ma[i], mb[i], overlap[i])
        fn_el[i] = f
        kn[i] = a
        ks[i] = b
        kr[i] = c
    return fn_el, kn, ks, kr
