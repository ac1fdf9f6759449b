"""Kozeny-Carman hydraulic conductivity (paper Eq. 8, Sec. 2.2.1)."""
from __future__ import annotations

import numpy as np

__all__ = ["kozeny_carman", "GAMMA_W_DEFAULT"]

GAMMA_W_DEFAULT = 1000.0 * 9.81  # unit weight of water (N/m^3)


def kozeny_carman(n, d_p, C0=5.0, rho_w=1000.0, g=9.81, mu=1e-3):
    """Hydraulic conductivity K = (1/C0) (1/Ss^2) (gamma_w/mu) n^3/(1-n)^2.

    Parameters
    ----------
    n : array_like
        Porosity (-), already bounded to (0, 1).
    d_p : float
        Particle diameter (m); specific surface Ss = 6/d_p (1/m).
    C0 : float
        Kozeny constant (-), 5 for clean sand.
    rho_w : float
        Water density (kg/m^3).
    g : float
        Gravity (m/s^2); gamma_w = rho_w g (N/m^3).
    mu : float
        Dynamic viscosity (Pa s).

    Returns
    -------
    ndarray
        K (m/s).
    """
    n = np.asarray(n, dtype=float)
    if np.any((n <= 0.0) | (n >= 1.0)):
        raise ValueError("Kozeny-Carman needs 0 < n < 1: bound the porosity first")
    ss = 6.0 / d_p
    return (1.0 / C0) * (1.0 / ss**2) * (rho_w * g / mu) * n**3 / (1.0 - n) ** 2
