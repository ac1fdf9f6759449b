"""Coupling between the particles (DEM) and the steady seepage field.

The DEM hands over plain numpy arrays (centres ``x, z``, radii ``r`` in m and
an ``alive`` mask) and receives a force per particle ``(fx, fz)`` in N per
metre of thickness.  One update bins the particles into the fluid cells
(porosity), maps porosity to Kozeny-Carman conductivity, solves the Darcy
problem with FiPy, reconstructs the hydraulic gradient and applies the
particle force law.

Gradient felt by the particles
------------------------------
``i = -grad h`` is taken piecewise constant per cell, reconstructed from the
scheme's own face normal gradients (``n_f . h.faceGrad``):
``grad_P = (1/A_P) sum_f (x_f - x_P)(n_f . grad h)_f L_f``.  It is exact for
a uniform gradient on any triangle, it uses the same face gradients that
carry the (mass-conserving) fluxes, and no-flow walls enter with zero normal
gradient, so no particle is pushed through a wall by a smeared gradient.
FiPy's cell ``h.grad`` instead averages interpolated face values, which on a
triangle mesh is off by a few per cent and leaks across walls.

Force models
------------
``"paper"`` (default, the reproduction)
    ``F = V_p gamma_w i`` with ``V_p = pi r^2 * 1 m`` (paper Eq. 9); no
    buoyancy.
``"buoyancy_drag"`` (physically consistent alternative, off by default)
    ``F = V_p gamma_w [ i / (1 - n) + e_z ]``: buoyancy ``V_p gamma_w`` upward
    plus the Darcy-consistent drag, the bulk seepage force ``gamma_w i`` per
    unit volume carried by the solid fraction ``1 - n`` of the host cell.

Top boundary (``top_boundary``)
------------------------------
``"head"`` (default): ``h = gwl`` on the water table, the top of the saturated
zone ``[0, gwl]``.  ``"flux"``: the paper's velocity inlet, a Darcy flux
``top_flux`` (m/s) into the top of the saturated zone; the head there follows
from the solve.  ``"onset_flux"``: the same velocity inlet with its flux taken from
the case's own onset: the first solve fixes ``h = gwl`` on the water table, its
inflow over the table's length becomes the inlet's Darcy flux, and that flux is
held for the rest of the run (no free parameter; a higher water table still
drives a larger gradient).  A fixed head lets the inflow grow without bound once
a pit joins the water table to the opening; this inlet keeps it at the onset's.  ``"recharge"``: rain on a dry surface, ``top_flux`` entering at
the ground surface; the fluid domain is then the whole box up to the surface,
treated as saturated with the Kozeny-Carman K (the steady infiltration reaches
the pipe through the ground above the water table at the saturated
conductivity), so the case's ``gwl`` does not enter the seepage problem.  With
a flux at the top the only fixed head is the defect's, and in steady state all
of the inflow ``top_flux * width`` leaves through the opening.

Particles whose centre is outside the fluid mesh (above the water table, in
the pipe, or not alive) get zero force in both models.

One file of about 700 lines: the coupling's state (mesh, porosity, solver, inlet, the
flow law's iteration and the checkpointed flux) is one object whose parts read each
other's fields at every solve; its pieces that stand alone (meshes, porosity, flow laws,
permeability) are modules of their own.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, fields
from typing import Optional

import numpy as np

from .flow_law import FLOW_LAWS, flow_law
from .permeability import kozeny_carman
from .porosity import METHODS, cell_porosity, disk_areas

__all__ = ["SeepageParams", "SeepageCoupling", "SeepageParamError", "particle_force"]


def particle_force(force_model, r, ix, iz, n, gamma_w):
    """Seepage force (N per m) on disks of radius ``r`` (m) in hydraulic gradient
    ``(ix, iz)`` (-), host-cell porosity ``n`` (-), unit weight of water ``gamma_w`` (N/m^3).

    ``"paper"``: ``V_p gamma_w i``; ``"buoyancy_drag"``: ``V_p gamma_w (i / (1 - n) + e_z)``.
    """
    w = disk_areas(r) * gamma_w  # V_p gamma_w
    if force_model == "paper":
        return w * ix, w * iz
    if force_model == "buoyancy_drag":
        s = 1.0 / (1.0 - n)
        return w * ix * s, w * (iz * s + 1.0)
    raise SeepageParamError(f"seepage.force_model = {force_model!r}; allowed: {_allowed(FORCE_MODELS)}")


class SeepageParamError(ValueError):
    """A seepage parameter is out of its allowed range."""


# The names the seepage model takes (the config's CHOICES are these: leakdem.config).
FORCE_MODELS = ("paper", "buoyancy_drag")
SOLVERS = ("lu", "cg-amg")
TOP_BOUNDARIES = ("head", "flux", "onset_flux", "recharge")
POROSITY_METHODS = METHODS


def _allowed(names):
    return ", ".join(repr(n) for n in names)


def _num(name, value, unit=""):
    return f"seepage.{name} = {value!r}{(' ' + unit) if unit else ''}"


@dataclass(frozen=True)
class SeepageParams:
    """Parameters of the seepage model (SI units).

    Geometry::

        width, height : box (m), default 8 x 4.
        xc, zc, rp : pipe centre and outer radius (m), default (4, 1), 0.5.
        defect_width : chord width W of the opening at the crown (m).
        gwl : groundwater level above the box bottom (m).  At or below the
            pipe crown ``zc + rp`` (including ``gwl <= 0``, no water) the
            coupling is inactive: no mesh, no solve, zero forces.

    Mesh::

        h_far, h_defect : element size far from / at the defect (m).
            Defaults 0.10 m (about 20 disks per cell, enough for a binned
            porosity) and 0.03 m (5 faces across W = 0.15 m).
        refine_radius : distance over which the size grows (m).

    Water and Kozeny-Carman::

        d_p : mean particle diameter (m); radii uniform in [6, 9] mm give
            0.015 m.  C0 : Kozeny constant (5).  rho_w (kg/m^3), g (m/s^2),
            mu (Pa s).

    Porosity::

        n_min, n_max : bounds applied before Kozeny-Carman.  0.10 lies just
            above the densest 2D packing of equal disks (0.093): lower values
            are binning artefacts (a disk counted in a cell smaller than
            itself).  0.90 keeps an emptied cell (cavity, n -> 1, K -> inf)
            finite, at about 1e4 times the K of the 0.16 bed: such a cell is
            then nearly equipotential, as free water is, while the matrix
            stays well conditioned.
        porosity_method : "centre" (paper), "area" or "kernel" (see ``porosity``).
        kernel_diameters : width of the smoothing kernel of ``"kernel"`` (side of
            its square support) in mean particle diameters ``d_p``; a physical
            length, independent of the fluid cells (see ``kernel``).

    Prescribed layers::

        k_layers : horizontal layers ``(z_bottom, z_top, multiplier)`` (m, m, -)
            multiplying the Kozeny-Carman K (default none); cut cells take the
            area-weighted mean, faces the layers' own value (see ``layers``).

    Force and coupling::

        force_model : "paper" or "buoyancy_drag".
        coupling_interval : DEM steps between solves.  Default 100: at a
            paper-style step of about 1.3e-5 s (0.2 sqrt(m_min/kn) for a 6 mm
            disk) that is 1.3 ms, in which a particle moving at 0.5 m/s
            travels 0.65 mm, about 2 % of the finest cell, while an update
            (about 0.06 s measured, 146k particles) costs about 4 % of the
            run at 1e7 particle-steps/s.
        porosity_tol : re-solve early when the largest change of bounded
            cell porosity since the last solve exceeds this (None: off).
        porosity_check_interval : steps between such checks (binning costs
            about as much as a few DEM steps).

    Solver::

        solver : "lu" or "cg-amg"; tolerance : relative residual.

    Top boundary and grain size by layer::

        top_boundary : "head" (h = gwl), "flux" or "recharge" (see module doc);
            top_flux : Darcy flux into the domain (m/s), read by "flux" and
            "recharge" only (must then be > 0; 0 otherwise).
        grain_layers : horizontal bands ``(z_bottom, z_top, d)`` (m) of a layered
            ground; a band's Kozeny-Carman K takes its own grain diameter ``d``
            instead of ``d_p``, as the multiplier ``(d / d_p)^2`` on the layers'
            face and cell values (see ``layers``), combined with ``k_layers``.

    Flow law (``leakdem.seepage.flow_law``)::

        law : "darcy" (default, the paper's ``i = q / K``) or "ergun"
            (``i = q / K + beta q^2``, ``beta = 1.75 (1 - n) / (g n^3 d_p)``), solved by
            Picard iteration on ``K_eff = K / (1 + beta K |q|)``; the stored cell
            conductivity is then ``K_eff``.  Ergun's ``beta`` takes ``d_p`` everywhere,
            so it is refused together with ``grain_layers``.
        ergun_tolerance : stop when the largest relative change of a cell's ``K_eff``
            falls below this, in (0, 1).
        ergun_max_iterations : cap on the linear solves of one Ergun update (>= 1);
            reaching it raises ``SeepageSolveError``.
    """

    width: float = 8.0
    height: float = 4.0
    gwl: float = 4.0
    xc: float = 4.0
    zc: float = 1.0
    rp: float = 0.5
    defect_width: float = 0.15
    h_far: float = 0.10
    h_defect: float = 0.03
    refine_radius: float = 1.0
    d_p: float = 0.015
    C0: float = 5.0
    rho_w: float = 1000.0
    g: float = 9.81
    mu: float = 1e-3
    n_min: float = 0.10
    n_max: float = 0.90
    porosity_method: str = "centre"
    kernel_diameters: float = 8.0
    k_layers: tuple = ()
    force_model: str = "paper"
    coupling_interval: int = 100
    porosity_tol: Optional[float] = 0.05
    porosity_check_interval: int = 20
    solver: str = "lu"
    tolerance: float = 1e-10
    # ((width m, angle deg from the crown), ...): openings anywhere on the pipe
    # (``leakdem.defects``); empty: one opening of ``defect_width`` at the crown.
    defects: tuple = ()
    top_boundary: str = "head"
    top_flux: float = 0.0
    grain_layers: tuple = ()
    law: str = "darcy"
    ergun_tolerance: float = 1e-4
    ergun_max_iterations: int = 50

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type in ("float", float) and not (isinstance(v, (int, float))
                                                    and math.isfinite(v)):
                raise SeepageParamError(f"{_num(f.name, v)} must be a finite number")
        pos = ["width", "height", "rp", "defect_width", "h_far", "h_defect",
               "d_p", "C0", "rho_w", "g", "mu", "tolerance", "kernel_diameters"]
        for k in pos:
            if getattr(self, k) <= 0:
                raise SeepageParamError(f"{_num(k, getattr(self, k))} must be > 0")
        if self.refine_radius < 0:
            raise SeepageParamError(f"{_num('refine_radius', self.refine_radius, 'm')} must be >= 0")
        if not (self.rp < self.xc < self.width - self.rp):
            raise SeepageParamError(
                f"{_num('xc', self.xc, 'm')} puts the pipe (radius {self.rp} m) outside "
                f"the box: allowed {self.rp} < xc < {self.width - self.rp}")
        if not (self.rp < self.zc < self.height - self.rp):
            raise SeepageParamError(
                f"{_num('zc', self.zc, 'm')} puts the pipe (radius {self.rp} m) outside "
                f"the box: allowed {self.rp} < zc < {self.height - self.rp}")
        if self.defect_width >= 2 * self.rp:
            raise SeepageParamError(
                f"{_num('defect_width', self.defect_width, 'm')} must be below the pipe "
                f"diameter {2 * self.rp} m")
        if self.gwl > self.height:
            raise SeepageParamError(
                f"{_num('gwl', self.gwl, 'm')} is above the box height {self.height} m")
        crown = self.zc + self.rp
        if crown < self.gwl < crown + self.h_defect:
            raise SeepageParamError(
                f"{_num('gwl', self.gwl, 'm')} leaves a saturated layer above the crown "
                f"({crown} m) thinner than h_defect = {self.h_defect} m: use gwl <= {crown} "
                f"(inactive) or gwl >= {crown + self.h_defect}")
        if self.h_defect > self.h_far:
            raise SeepageParamError(
                f"{_num('h_defect', self.h_defect, 'm')} must not exceed h_far = {self.h_far} m")
        if not (0.0 < self.n_min < self.n_max < 1.0):
            raise SeepageParamError(
                f"seepage.n_min = {self.n_min}, seepage.n_max = {self.n_max}: "
                "need 0 < n_min < n_max < 1")
        if self.porosity_method not in POROSITY_METHODS:
            raise SeepageParamError(
                f"{_num('porosity_method', self.porosity_method)}; allowed: {_allowed(POROSITY_METHODS)}")
        if self.k_layers:
            from .layers import check_layers
            try:
                check_layers(self.k_layers)
            except (ValueError, TypeError) as exc:
                raise SeepageParamError(f"{_num('k_layers', self.k_layers)}: {exc}") from None
        if self.force_model not in FORCE_MODELS:
            raise SeepageParamError(
                f"{_num('force_model', self.force_model)}; allowed: {_allowed(FORCE_MODELS)}")
        if self.solver not in SOLVERS:
            raise SeepageParamError(f"{_num('solver', self.solver)}; allowed: {_allowed(SOLVERS)}")
        for k in ("coupling_interval", "porosity_check_interval"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise SeepageParamError(f"{_num(k, v, 'steps')} must be an integer >= 1")
        if self.porosity_tol is not None and not (
                isinstance(self.porosity_tol, (int, float)) and 0 < self.porosity_tol < 1):
            raise SeepageParamError(
                f"{_num('porosity_tol', self.porosity_tol)} must be None or in (0, 1)")
        if self.tolerance > 1e-4:
            raise SeepageParamError(f"{_num('tolerance', self.tolerance)} must be <= 1e-4")
        if self.defects:
            from ..defects import solid_arcs
            try:
                solid_arcs(self.defects, self.rp)
            except (ValueError, TypeError) as exc:
                raise SeepageParamError(f"{_num('defects', self.defects)}: {exc}") from None
        if self.top_boundary not in TOP_BOUNDARIES:
            raise SeepageParamError(
                f"{_num('top_boundary', self.top_boundary)}; allowed: {_allowed(TOP_BOUNDARIES)}")
        if self.top_boundary in ("head", "onset_flux"):
            if self.top_flux != 0:
                raise SeepageParamError(
                    f"{_num('top_flux', self.top_flux, 'm/s')} is read only by top_boundary 'flux' "
                    f"or 'recharge'; with {self.top_boundary!r} it must be 0")
        elif not self.top_flux > 0:
            raise SeepageParamError(
                f"{_num('top_flux', self.top_flux, 'm/s')} must be a Darcy flux > 0 into the "
                f"domain with top_boundary {self.top_boundary!r}")
        for band in self.grain_layers:
            if len(band) != 3 or not (band[1] > band[0] and band[2] > 0):
                raise SeepageParamError(
                    f"{_num('grain_layers', self.grain_layers)}: need (z_bottom, z_top, d) with "
                    "z_bottom < z_top and d > 0")
        if self.law not in FLOW_LAWS:
            raise SeepageParamError(f"{_num('law', self.law)}; allowed: {_allowed(FLOW_LAWS)}")
        if not 0 < self.ergun_tolerance < 1:
            raise SeepageParamError(f"{_num('ergun_tolerance', self.ergun_tolerance)} must be in (0, 1)")
        v = self.ergun_max_iterations
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise SeepageParamError(f"{_num('ergun_max_iterations', v)} must be an integer >= 1")
        if self.law == "ergun" and self.grain_layers:
            # beta would need each band's own diameter, as K gets it; not done: refuse.
            raise SeepageParamError(
                f"{_num('law', self.law)} with grain_layers: Ergun's beta takes d_p "
                "everywhere and would ignore the bands' diameters")

    @property
    def active(self) -> bool:
        """True when water stands above the pipe crown (a flow to solve), or rain
        recharges the ground from its surface."""
        return self.top_boundary == "recharge" or self.gwl > self.zc + self.rp

    @property
    def z_top(self) -> float:
        """Top of the fluid domain (m): the water table, or the surface under recharge."""
        return float(self.height if self.top_boundary == "recharge" else min(self.gwl, self.height))

    def conductivity_layers(self) -> tuple:
        """``k_layers`` times the grain-size multipliers ``(d / d_p)^2`` of
        ``grain_layers``: one list of disjoint ``(z_bottom, z_top, multiplier)``."""
        if not self.grain_layers:
            return tuple(self.k_layers)
        from .layers import combine_layers
        grain = [(a, b, (d / self.d_p) ** 2) for a, b, d in self.grain_layers]
        return tuple(combine_layers(self.k_layers, grain))

    @property
    def kernel_width(self) -> float:
        """Side of the porosity kernel's support (m): ``kernel_diameters * d_p``."""
        return self.kernel_diameters * self.d_p

    @property
    def gamma_w(self) -> float:
        """Unit weight of water (N/m^3)."""
        return self.rho_w * self.g

    def mesh_geometry(self):
        from .mesh import MeshGeometry
        return MeshGeometry(width=float(self.width), z_top=self.z_top,
                            xc=float(self.xc), zc=float(self.zc), rp=float(self.rp),
                            defect_width=float(self.defect_width), h_far=float(self.h_far),
                            h_defect=float(self.h_defect),
                            refine_radius=float(self.refine_radius),
                            defects=tuple((float(w), float(a)) for w, a in self.defects))


class SeepageCoupling:
    """Seepage field and particle forces for a DEM run.

    Parameters
    ----------
    params : SeepageParams
    cache_dir : path-like
        Where gmsh meshes are cached (by a hash of their geometry).

    Notes
    -----
    Usage in a DEM loop::

        cpl = SeepageCoupling(SeepageParams(gwl=4.0), "results/mesh")
        for step in range(n_steps):
            if cpl.should_update(step, x, z, r, alive):
                fx, fz = cpl.update(x, z, r, alive, step=step)
            ...

    When ``params.active`` is False nothing is meshed or imported and every
    update returns zero forces.
    """

    last_law_iterations = 0  # linear solves of the last update's flow law (Ergun: Picard)

    def __init__(self, params: SeepageParams, cache_dir):
        self.params = params
        self.cache_dir = os.fspath(cache_dir)
        self.fluid = None
        self.solver = None
        self.kernel = None
        self.mesh_path = None
        self.last_solve_step = None
        self.n_solves = 0
        self.onset_flux = None  # onset_flux: the inlet's flux (m/s) once the first solve fixed it
        self.timings = {}
        self._head = self._grad = self._n = self._n_raw = self._K = self._fluxes = None
        if params.active:
            self._build()

    # ------------------------------------------------------------------ setup
    @property
    def active(self) -> bool:
        return self.params.active

    def _build(self):
        from .darcy import DarcySolver, load_fluid_mesh
        from .mesh import build_mesh_file

        p = self.params
        geom = p.mesh_geometry()
        self.mesh_path = build_mesh_file(geom, self.cache_dir)
        self.fluid = load_fluid_mesh(self.mesh_path)
        self.defect_elevation = geom.defect_elevation
        defect_head = float(geom.defect_elevation)
        if p.defects:
            # Openings away from the crown span a range of elevation: zero pressure on each
            # face (h = z there), its mean over the openings' faces as the one elevation.
            defect_head = self.fluid.face_centres[:, 1].copy()
            self.defect_elevation = float(defect_head[self.fluid.boundary["defect"]].mean())
        self.z_top = geom.z_top
        self._defect_head = defect_head
        if p.top_boundary == "flux" or p.top_boundary == "recharge":
            self.solver = self._solver_with_inlet(float(p.top_flux))
        else:  # head, and onset_flux until its first solve has fixed the flux
            self.solver = self._solver_with_inlet(None)
        if p.porosity_method == "kernel":
            from .kernel import KernelSolidFraction
            self.kernel = KernelSolidFraction(self.fluid.vertices, self.fluid.triangles,
                                              p.kernel_width, pipe=(p.xc, p.zc, p.rp))

    def _solver_with_inlet(self, top_flux):
        """The Darcy solver with ``h = gwl`` on the top (``top_flux`` None) or the velocity
        inlet ``top_flux`` (m/s into the domain) there; zero pressure on the opening."""
        from .darcy import DarcySolver
        p = self.params
        heads = {"defect": self._defect_head}
        fluxes = None
        if top_flux is None:
            heads["top"] = float(p.gwl)
        else:
            fluxes = {"top": float(top_flux)}
        return DarcySolver(self.fluid, heads, solver=p.solver, tolerance=p.tolerance,
                           layers=p.conductivity_layers() or None, fixed_fluxes=fluxes)

    @property
    def top_length(self) -> float:
        """Length of the top of the fluid domain (m)."""
        top = self.fluid.boundary["top"]
        return float(self.fluid.face_lengths[top].sum())

    def _fix_onset_flux(self, K, n):
        """``onset_flux``: solve once with the head on the water table (under the run's
        flow law), and from then on hold its inflow as the inlet's Darcy flux (m/s)."""
        self._law_solve(K, n)
        self.onset_flux = -self.solver.boundary_flux("top") / self.top_length
        self.solver = self._solver_with_inlet(self.onset_flux)

    def _law_solve(self, K, n):
        """Solve the head with the flow law on Kozeny-Carman's ``K``; returns the cell
        conductivity the solve used (layers' multiplier included)."""
        p = self.params
        if p.law == "darcy":
            self._head = self.solver.solve(K)
            if self.solver.cell_multiplier is not None:
                K = K * self.solver.cell_multiplier  # the cell value: area-weighted mean
            self.last_law_iterations = 1
            return K
        # The law iterates on the cell conductivity (layers' multiplier included); the
        # solver takes it without the multiplier, which it applies itself.
        m = 1.0 if self.solver.cell_multiplier is None else self.solver.cell_multiplier

        def cell_flux(K_cell):
            self._head = self.solver.solve(K_cell / m)
            g = self.fluid.cell_gradient(self.solver.face_normal_gradient())
            return K_cell * np.hypot(g[:, 0], g[:, 1])

        K, self.last_law_iterations = flow_law(
            p.law, p.ergun_tolerance, p.ergun_max_iterations).solve(K * m, n, p.d_p, p.g, cell_flux)
        return K

    # ------------------------------------------------------------- scheduling
    def should_update(self, step, x=None, z=None, r=None, alive=None) -> bool:
        """Whether to re-solve at DEM step ``step``.

        True on the first call, every ``coupling_interval`` steps, and (when
        particle arrays are given and ``porosity_tol`` is set) at every
        ``porosity_check_interval``-th step on which the largest cell
        porosity change since the last solve exceeds ``porosity_tol``.
        Always False when inactive after the first update.
        """
        p = self.params
        if self.last_solve_step is None:
            return True
        if not self.active:
            return False
        since = step - self.last_solve_step
        if since >= p.coupling_interval:
            return True
        if (p.porosity_tol is not None and x is not None
                and since % p.porosity_check_interval == 0 and since > 0):
            n, _ = self._bounded_porosity(x, z, r, alive)
            return bool(np.max(np.abs(n - self._n)) > p.porosity_tol)
        return False

    # ----------------------------------------------------------------- update
    def _bounded_porosity(self, x, z, r, alive):
        n_raw, host = cell_porosity(self.fluid.locator, self.fluid.cell_areas,
                                    x, z, r, alive, method=self.params.porosity_method,
                                    kernel=self.kernel)
        return np.clip(n_raw, self.params.n_min, self.params.n_max), (n_raw, host)

    def update(self, x, z, r, alive=None, step=None):
        """Re-solve the seepage field for the packing and return the forces.

        Parameters
        ----------
        x, z, r : (np,) array_like
            Particle centres and radii (m).
        alive : (np,) bool array_like, optional
            Particles still in the model (default: all).
        step : int, optional
            DEM step, recorded for :meth:`should_update`.

        Returns
        -------
        fx, fz : (np,) ndarray
            Force per particle (N per m of thickness).
        """
        x = np.asarray(x, dtype=float)
        self.last_solve_step = 0 if step is None else int(step)
        if not self.active:
            self.timings = {}
            return np.zeros_like(x), np.zeros_like(x)
        p = self.params
        t0 = time.perf_counter()
        n, (n_raw, host) = self._bounded_porosity(x, z, r, alive)
        t1 = time.perf_counter()
        K = kozeny_carman(n, p.d_p, C0=p.C0, rho_w=p.rho_w, g=p.g, mu=p.mu)
        t2 = time.perf_counter()
        if p.top_boundary == "onset_flux" and self.onset_flux is None:
            self._fix_onset_flux(K, n)
        K = self._law_solve(K, n)
        t3 = time.perf_counter()
        self._grad = self.fluid.cell_gradient(self.solver.face_normal_gradient())
        self._n, self._n_raw, self._K = n, n_raw, K
        # Fluxes belong to this solve: take them now, not lazily later.
        sv = self.solver
        self._fluxes = np.array([-sv.boundary_flux("top"), sv.boundary_flux("defect"),
                                 sv.boundary_flux("walls"), sv.boundary_flux("pipe"), self._top_head()])
        fx, fz = self._forces(host, r)
        t4 = time.perf_counter()
        self.n_solves += 1
        self.timings = {"porosity": t1 - t0, "permeability": t2 - t1,
                        "solve": t3 - t2, "gradient_forces": t4 - t3, "total": t4 - t0}
        return fx, fz

    def forces(self, x, z, r, alive=None):
        """Forces on the current positions from the last solved field."""
        x = np.asarray(x, dtype=float)
        if not self.active or self._grad is None:
            return np.zeros_like(x), np.zeros_like(x)
        from .porosity import host_cells
        return self._forces(host_cells(self.fluid.locator, x, z, alive), r)

    def _forces(self, host, r):
        p = self.params
        inside = host >= 0
        fx = np.zeros(host.shape[0])
        fz = np.zeros(host.shape[0])
        hc = host[inside]
        fx[inside], fz[inside] = particle_force(
            p.force_model, np.asarray(r, float)[inside], -self._grad[hc, 0], -self._grad[hc, 1],
            self._n[hc], p.gamma_w)
        return fx, fz

    # ------------------------------------------------------------- checkpoint
    _STATE = ("_head", "_grad", "_n", "_n_raw", "_K", "_fluxes")

    def state(self) -> dict:
        """What a restart needs to continue identically (arrays may be None)."""
        out = {name: getattr(self, name) for name in self._STATE}
        out["last_solve_step"] = -1 if self.last_solve_step is None else int(self.last_solve_step)
        out["n_solves"] = int(self.n_solves)
        out["onset_flux"] = math.nan if self.onset_flux is None else float(self.onset_flux)
        return out

    def restore(self, state: dict) -> None:
        """Undo to a ``state()``; the mesh and solver are rebuilt from the parameters."""
        for name in self._STATE:
            setattr(self, name, state.get(name))
        last = int(state["last_solve_step"])
        self.last_solve_step = None if last < 0 else last
        self.n_solves = int(state["n_solves"])
        q = state.get("onset_flux")
        q = None if q is None or not math.isfinite(float(q)) else float(q)
        if q is not None and self.active and self.params.top_boundary == "onset_flux":
            self.solver = self._solver_with_inlet(q)
        self.onset_flux = q

    # -------------------------------------------------------------- accessors
    @property
    def head(self):
        """Cell heads of the last solve (m), or None."""
        return self._head

    @property
    def hydraulic_gradient(self):
        """Cell hydraulic gradient ``i = -grad h`` (nc, 2), or None."""
        return None if self._grad is None else -self._grad

    @property
    def porosity(self):
        """Bounded cell porosity used in the last solve (-)."""
        return self._n

    @property
    def porosity_raw(self):
        """Unbounded binned cell porosity of the last solve (-)."""
        return self._n_raw

    @property
    def conductivity(self):
        """Cell Kozeny-Carman K of the last solve (m/s)."""
        return self._K

    @property
    def cell_centres(self):
        return None if self.fluid is None else self.fluid.cell_centres

    @property
    def triangles(self):
        return None if self.fluid is None else self.fluid.triangles

    @property
    def vertices(self):
        return None if self.fluid is None else self.fluid.vertices

    @property
    def n_cells(self) -> int:
        return 0 if self.fluid is None else self.fluid.n_cells

    def darcy_flux(self):
        """Cell Darcy flux ``q = K i`` (nc, 2) in m/s."""
        return None if self._grad is None else -self._K[:, None] * self._grad

    def seepage_velocity(self):
        """Cell seepage (pore) velocity ``v = q / n`` (nc, 2) in m/s."""
        q = self.darcy_flux()
        return None if q is None else q / self._n[:, None]

    def flow_regime(self) -> dict:
        """Where Darcy's law stands in the last solve.

        ``re_mean``: the area-weighted mean over the cells, and ``re_opening`` the value
        of the flow through the opening, of Ergun's particle Reynolds number
        ``Re = rho_w |q| d_p / (mu (1 - n))`` (q the Darcy flux; Darcy holds to Re of about
        1-10); ``orifice_ratio``: the inflow over what the opening could pass as a free
        orifice under the whole head, ``W sqrt(2 g (gwl - z_defect))``, above 1 no porous
        flow law describes the water any more; ``top_head``: the mean head on the top of
        the domain (the water table's, gwl, with a fixed head; what the inlet's flux needs
        with a velocity inlet)."""
        nan = {"re_mean": math.nan, "re_opening": math.nan, "orifice_ratio": math.nan, "top_head": math.nan}
        if not self.active or self._head is None:
            return nan
        p = self.params
        q = np.hypot(*self.darcy_flux().T)
        re = p.rho_w * q * p.d_p / (p.mu * (1.0 - self._n))
        area = self.fluid.cell_areas
        defect = self.fluid.boundary["defect"]
        cells = np.unique(self.fluid.face_cells[defect, 0])
        cells = cells[cells >= 0]
        n_open = float(np.average(self._n[cells], weights=area[cells])) if cells.size else math.nan
        width = float(self.fluid.face_lengths[defect].sum())
        q_open = float(self._fluxes[1]) / width if width > 0 else math.nan
        re_open = p.rho_w * abs(q_open) * p.d_p / (p.mu * (1.0 - n_open))
        dh = float(p.gwl) - float(self.defect_elevation)
        bound = width * math.sqrt(2.0 * p.g * dh) if dh > 0 else math.nan
        top_head = float(self._fluxes[4]) if self._fluxes.size > 4 else math.nan
        return {"re_mean": float(np.average(re, weights=area)), "re_opening": float(re_open),
                "orifice_ratio": float(self._fluxes[0]) / bound if bound > 0 else math.nan,
                "top_head": top_head}

    def _top_head(self) -> float:
        """The mean head on the top faces of the solve just made: each face's cell value
        carried to the face along the scheme's own normal gradient (exactly gwl on a
        fixed-head face). Taken at the solve, so a restart records what the run did."""
        fl = self.fluid
        top = np.flatnonzero(fl.boundary["top"])
        if not top.size:
            return math.nan
        tc = fl.face_cells[top, 0]
        d = np.sum((fl.face_centres[top] - fl.cell_centres[tc]) * fl.face_normals[top], axis=1)
        h_face = self._head[tc] + self.solver.face_normal_gradient()[top] * d
        return float(np.average(h_face, weights=fl.face_lengths[top]))

    def boundary_fluxes(self):
        """Volumetric fluxes of the last solve (m^3/s per m of thickness).

        Returns
        -------
        dict
            ``inflow_top`` (into the domain through the water table),
            ``outflow_defect`` (out through the opening), ``walls`` and
            ``pipe`` (outward, zero up to round-off), and
            ``imbalance`` = (inflow_top - outflow_defect) / outflow_defect.
        """
        if not self.active or self._head is None:
            return {"inflow_top": 0.0, "outflow_defect": 0.0, "walls": 0.0,
                    "pipe": 0.0, "imbalance": 0.0}
        qin, qout, walls, pipe = (float(v) for v in self._fluxes[:4])
        return {"inflow_top": qin, "outflow_defect": qout, "walls": walls, "pipe": pipe,
                "imbalance": (qin - qout) / qout if qout != 0 else float("nan")}
