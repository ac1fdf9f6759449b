"""PFC "linear" contact model with "rrlinear" rolling resistance, as a numba kernel.

The law is stateless: geometry and relative motion in, forces and updated history out.
Ball-ball and ball-wall contacts share it (YADE's split of geometry, parameters, law).
Composition order (LAMMPS granular): normal spring, normal dashpot, Coulomb-limited
shear spring, shear dashpot, limited rolling moment.

Sign conventions (2D, z up). For a contact between body ``a`` and body ``b`` the unit
normal ``n`` points from ``a`` to ``b`` and the tangent is ``t = (-n_z, n_x)``. Forces are
those acting on ``b`` (``a`` receives the opposite): ``F_b = fn * n + fs * t``; ``fn > 0``
pushes the bodies apart (compression positive). The rolling moment ``mr`` acts on ``b``
and ``-mr`` on ``a``.
"""
from __future__ import annotations

import numba as nb
import numpy as np

# Dashpot modes exactly as PFC's linear model ``dp_mode``.
DASHPOT_FULL = 0  # full normal and shear dashpots (PFC default)
DASHPOT_NO_TENSION = 1  # total normal force never tensile
DASHPOT_SLIP_OFF = 2  # shear dashpot off while the contact slides
DASHPOT_NO_TENSION_SLIP_OFF = 3


@nb.njit(inline="always", cache=True)
def linear_rolling_force(overlap, vn, vs, dw, kn, ks, kr, cn, cs, mu, mu_r, rbar_roll,
                         fs_old, mr_old, dt, dashpot_mode):
    """One contact update of PFC's linear + rolling-resistance-linear model.

    Parameters
    ----------
    overlap : float
        Overlap (m), > 0 in contact.
    vn, vs : float
        Normal and shear components (m/s) of the velocity of ``b``'s contact point
        relative to ``a``'s; ``vn > 0`` separates.
    dw : float
        Relative angular velocity ``w_b - w_a`` (rad/s).
    kn, ks : float
        Normal and shear stiffness (N/m per metre of thickness).
    kr : float
        Rolling stiffness ``ks * Rbar**2`` (N m/rad).
    cn, cs : float
        Normal and shear dashpot coefficients ``2 beta sqrt(m_c k)`` (N s/m).
    mu, mu_r : float
        Sliding and rolling friction coefficients (-).
    rbar_roll : float
        Effective rolling radius ``R1 R2 / (R1 + R2)`` (wall: ``R``) (m).
    fs_old, mr_old : float
        Linear shear force (N) and rolling moment (N m) carried from the last step.
    dt : float
        Timestep (s).
    dashpot_mode : int
        One of the ``DASHPOT_*`` codes.

    Returns
    -------
    fn, fs, mr, fs_new, mr_new : float
        Total normal and shear force on ``b`` (N), rolling moment on ``b`` (N m), and
        the linear shear force and rolling moment to carry to the next step.
    """
    fn_lin = kn * overlap
    # Incremental shear spring: the force opposes the relative shear displacement.
    fs_lin = fs_old - ks * vs * dt
    fs_max = mu * fn_lin
    sliding = False
    if abs(fs_lin) > fs_max:
        fs_lin = fs_max if fs_lin > 0.0 else -fs_max
        sliding = True
    fn_dash = -cn * vn
    if dashpot_mode == DASHPOT_NO_TENSION or dashpot_mode == DASHPOT_NO_TENSION_SLIP_OFF:
        if fn_lin + fn_dash < 0.0:
            fn_dash = -fn_lin
    fs_dash = -cs * vs
    if sliding and (dashpot_mode == DASHPOT_SLIP_OFF or dashpot_mode == DASHPOT_NO_TENSION_SLIP_OFF):
        fs_dash = 0.0
    # Rolling resistance: incremental moment from the relative rotation, capped.
    mr = mr_old - kr * dw * dt
    mr_max = mu_r * rbar_roll * fn_lin
    if abs(mr) > mr_max:
        mr = mr_max if mr > 0.0 else -mr_max
    return fn_lin + fn_dash, fs_lin + fs_dash, mr, fs_lin, mr


@nb.njit(inline="always", cache=True)
def ball_ball_constants(ra, rb, ma, mb, e_star, kappa, beta_n, beta_s):
    """Stiffness and damping of a ball-ball contact (PFC linear, deformability method).

    ``kn = A E* / L`` with ``A = 2 min(Ra, Rb) t`` and ``L = Ra + Rb`` (t = 1 m);
    ``ks = kn / kappa``; ``kr = ks Rbar^2`` with ``Rbar = Ra Rb / (Ra + Rb)``;
    dashpots from the critical damping of the reduced mass ``m_c = ma mb / (ma + mb)``.
    """
    kn = 2.0 * min(ra, rb) * e_star / (ra + rb)
    ks = kn / kappa
    rbar = ra * rb / (ra + rb)
    kr = ks * rbar * rbar
    mc = ma * mb / (ma + mb)
    cn = 2.0 * beta_n * np.sqrt(mc * kn)
    cs = 2.0 * beta_s * np.sqrt(mc * ks)
    return kn, ks, kr, cn, cs, rbar


@nb.njit(inline="always", cache=True)
def ball_wall_constants(r, m, e_star, kappa, beta_n, beta_s):
    """Stiffness and damping of a ball-facet contact: ``rbar = R``, ``L = R``, ``m_c = m``."""
    kn = 2.0 * e_star
    ks = kn / kappa
    kr = ks * r * r
    cn = 2.0 * beta_n * np.sqrt(m * kn)
    cs = 2.0 * beta_s * np.sqrt(m * ks)
    return kn, ks, kr, cn, cs, r
