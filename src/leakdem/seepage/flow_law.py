"""Seepage flow laws: Darcy (the paper's) and Ergun (Forchheimer), one face for both.

Darcy: ``i = q / K``.  Ergun: ``i = q / K + beta q^2`` with ``K`` the Kozeny-Carman
conductivity of the cell and ``beta = 1.75 (1 - n) / (g n^3 d_p)`` (s^2/m^2), Ergun's
inertial term in head units.  Ergun is solved as ``div(K_eff grad h) = 0`` with
``K_eff = K / (1 + beta K |q|)`` by Picard iteration on ``K_eff``.  Darcy stays the
default (the paper's law); Ergun measures where Darcy stops describing the water.

A law takes the cell ``K``, porosity ``n``, grain diameter ``d_p``, gravity ``g`` and a
callable ``solve_flux(K_eff) -> |q|`` (one linear solve, cell Darcy flux magnitudes in
m/s) and returns ``(K_eff, iterations)``: the conductivity of the *last* solve, so heads,
fluxes and mass balances all belong to one linear problem.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["FLOW_LAWS", "ERGUN_INERTIAL", "DarcyLaw", "ErgunLaw", "ergun_beta", "flow_law"]

FLOW_LAWS = ("darcy", "ergun")
ERGUN_INERTIAL = 1.75  # Ergun's inertial constant (-)

SolveFlux = Callable[[np.ndarray], np.ndarray]


def ergun_beta(n, d_p, g: float) -> np.ndarray:
    """Ergun's inertial coefficient ``1.75 (1 - n) / (g n^3 d_p)`` in s^2/m^2."""
    n = np.asarray(n, dtype=float)
    return ERGUN_INERTIAL * (1.0 - n) / (g * n**3 * np.asarray(d_p, dtype=float))


@dataclass(frozen=True)
class DarcyLaw:
    """``i = q / K``: one linear solve."""

    def solve(self, K: np.ndarray, n: np.ndarray, d_p, g: float,
              solve_flux: SolveFlux) -> tuple[np.ndarray, int]:
        solve_flux(K)
        return K, 1


@dataclass(frozen=True)
class ErgunLaw:
    """``i = q / K + beta q^2`` by Picard iteration on ``K_eff = K / (1 + beta K |q|)``.

    tolerance : stop when ``max |K_target / K_eff - 1|`` over cells is below it, with
        ``K_target`` the conductivity the last solve's flux asks for (the fixed-point
        residual, independent of the relaxation).
    max_iterations : cap on linear solves; reaching it raises ``SeepageSolveError``.
    relaxation : weight of the new value in log space (see ``solve``).
    """

    tolerance: float = 1e-4
    max_iterations: int = 50
    relaxation: float = 0.5

    def solve(self, K: np.ndarray, n: np.ndarray, d_p, g: float,
              solve_flux: SolveFlux) -> tuple[np.ndarray, int]:
        K = np.asarray(K, dtype=float)
        bK = ergun_beta(n, d_p, g) * K  # beta K (s/m): the inertial term is bK |q| relative to 1
        K_eff = K
        change = np.inf
        for it in range(1, self.max_iterations + 1):
            q = np.asarray(solve_flux(K_eff), dtype=float)
            ratio = K / (1.0 + bK * q) / K_eff  # K_target / K_eff
            change = float(np.max(np.abs(ratio - 1.0)))
            if change < self.tolerance:
                return K_eff, it
            # Plain Picard (K_eff <- K_target) oscillates: with a = beta K q, the map's slope
            # in log K_eff is -a s / (1 + a) (s = dlog q / dlog K_eff, 1 in a column), so it
            # flips sign each step and contracts ever more slowly as a grows (inertia-
            # dominated cavity cells).  Relaxing in log space with weight w gives the slope
            # (1 - w) - w a s / (1 + a): at w = 0.5 it lies in (0, 0.5] for any a >= 0 and
            # 0 <= s <= 1, a monotone contraction; log space keeps K_eff positive.
            K_eff = K_eff * ratio ** self.relaxation
        from .darcy import SeepageSolveError  # here: importing this module stays light
        raise SeepageSolveError(
            f"Ergun seepage (Picard on K_eff) did not converge: relative change of K_eff "
            f"{change:.3e} >= seepage.ergun_tolerance {self.tolerance:.1e} after "
            f"seepage.ergun_max_iterations = {self.max_iterations} solves")


def flow_law(name: str, tolerance: float = 1e-4, max_iterations: int = 50):
    """The law called ``name`` (one of ``FLOW_LAWS``)."""
    if name == "darcy":
        return DarcyLaw()
    if name == "ergun":
        return ErgunLaw(tolerance=float(tolerance), max_iterations=int(max_iterations))
    raise ValueError(f"seepage.law = {name!r}; allowed: {', '.join(map(repr, FLOW_LAWS))}")
