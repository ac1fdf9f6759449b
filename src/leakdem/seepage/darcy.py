"""Steady Darcy flow ``div(K grad h) = 0`` on the fluid mesh, solved with FiPy.

Discretisation
--------------
FiPy's ``DiffusionTerm`` is a two-point flux scheme: the flux through a face
is ``K_f L_f (h_2 - h_1) / d_12`` with ``d_12`` the distance between the two
cell centres.  That is consistent only when the centre-to-centre line is
normal to the face.  With FiPy's default cell centres (centroids) on gmsh
triangles it is not: measured here, a linear head between fixed heads came
out wrong by 2 % of its range at h = 0.2 m and the error fell only at first
order.  :class:`FluidMesh` therefore loads the gmsh mesh with **circumcentres**
as cell centres (the Delaunay-Voronoi dual), which makes every centre-to-
centre line normal to its face: a linear head is then reproduced to round-off
and the head converges at second order (see tests).  The rare cell whose
circumcentre would break the scheme (a boundary edge opposite an obtuse
angle, or a non-Delaunay pair) falls back to its centroid; the count is kept
in ``FluidMesh.n_centroid_cells``.

Face conductivity is the harmonic mean of the two cell values (FiPy's
``harmonicFaceValue``), the series-resistance value for flow across a face.

Linear solver (chosen by measurement, ``benchmarks/bench_seepage.py``)
----------------------------------------------------------------------
Default ``"lu"``: scipy's sparse direct LU (SuperLU) through FiPy's
``LinearLUSolver``.  On the 8 m x 4 m case mesh (8,294 cells, binned
Kozeny-Carman K of 146,000 particles) the solve took 0.028-0.036 s with a
relative residual of 1e-16 and a mass imbalance of 2e-11; ``"cg-amg"``
(FiPy's ``LinearCGSolver`` preconditioned by pyamg smoothed aggregation,
warm-started from the previous head) took 0.067-0.071 s in 40 iterations to
a residual of 7e-11 (mass imbalance 3e-6).  LU is also indifferent to the
K contrast (up to 1e4 between n_min and n_max).  ``"cg-amg"`` remains the
choice for meshes of several 1e5 cells, where LU fill-in grows.  Either way the solve is checked: FiPy only warns on
failure, so the true relative residual ``|b - A h| / |b|`` is recomputed and a
:class:`SeepageSolveError` raised above the tolerance.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import RunFailedError
from . import _fipy_env  # noqa: F401  (PATH for FiPy's gmsh check)
from .locate import TriangleLocator

__all__ = ["FluidMesh", "DarcySolver", "SeepageSolveError", "load_fluid_mesh", "FiPyInternalsError",
           "check_cell_distances", "FIPY_VERIFIED"]

# The FiPy release the circumcentre override was verified against (pyproject pins it):
# the override replaces FiPy's private ``Gmsh2D._calcCellCenters``, and the two-point
# flux then uses ``mesh._cellDistances``; ``check_cell_distances`` asserts at every mesh
# load that FiPy uses the circumcentre distances, so a FiPy that renames or bypasses
# either fails loudly at once instead of solving on centroid distances.
FIPY_VERIFIED = "4.0.3"


class FiPyInternalsError(RuntimeError):
    """FiPy's private mesh geometry is not what the circumcentre override expects."""


class SeepageSolveError(RunFailedError):
    """The linear solve of the Darcy problem did not converge."""


def _circumcentre_mesh_class():
    import fipy as fp
    from fipy.tools import numerix

    class _CircumcentreGmsh2D(fp.Gmsh2D):
        """Gmsh2D whose cell centres are triangle circumcentres (see module doc)."""

        def _calcCellCenters(self):
            vid = np.asarray(self._orderedCellVertexIDs)       # (3, nc)
            vx = np.asarray(self.vertexCoords)[:, vid]          # (2, 3, nc)
            centroid = vx.mean(axis=1)
            ax, az = vx[0, 0], vx[1, 0]
            bx, bz = vx[0, 1] - ax, vx[1, 1] - az
            cx, cz = vx[0, 2] - ax, vx[1, 2] - az
            d = 2.0 * (bx * cz - bz * cx)
            b2, c2 = bx * bx + bz * bz, cx * cx + cz * cz
            cc = np.array([ax + (cz * b2 - bz * c2) / d,
                           az + (bx * c2 - cx * b2) / d])
            centres = _guard_centres(self, cc, centroid)
            self._leakdem_centres = centres  # what check_cell_distances compares FiPy's with
            return numerix.array(centres)

    return _CircumcentreGmsh2D


def _guard_centres(mesh, cc, centroid, max_pass=5):
    """Replace circumcentres that break the two-point flux by centroids."""
    fv = np.asarray(mesh.faceVertexIDs)
    fcm = mesh.faceCellIDs
    c0 = np.asarray(np.ma.filled(fcm[0], -1))
    c1 = np.asarray(np.ma.filled(fcm[1], -1))
    vx = np.asarray(mesh.vertexCoords)
    p, q = vx[:, fv[0]], vx[:, fv[1]]
    mid = 0.5 * (p + q)
    t = q - p
    length = np.hypot(t[0], t[1])
    n = np.array([t[1], -t[0]]) / length
    # Orient n away from cell 0 (its centroid is strictly inside).
    sgn = np.sign(np.sum((mid - centroid[:, c0]) * n, axis=0))
    n = n * sgn
    centres = cc.copy()
    bad = np.zeros(cc.shape[1], dtype=bool)
    interior = c1 >= 0
    tol = 1e-3 * length
    for _ in range(max_pass):
        s0 = np.sum((mid - centres[:, c0]) * n, axis=0)
        s = s0.copy()
        s[interior] += np.sum((centres[:, c1[interior]] - mid[:, interior])
                              * n[:, interior], axis=0)
        viol = s <= tol
        if not viol.any():
            break
        new = np.zeros_like(bad)
        new[c0[viol]] = True
        new[c1[viol & interior]] = True
        new &= ~bad
        if not new.any():
            break
        bad |= new
        centres[:, bad] = centroid[:, bad]
    mesh._n_centroid_cells = int(bad.sum())
    return centres


def check_cell_distances(mesh, rtol=1e-9):
    """Assert that FiPy's scheme uses the circumcentre geometry of ``mesh``: its cell
    centres are the ones the override computed, and the cell distances of its two-point
    flux (``mesh._cellDistances``: centre to centre across an interior face, centre to
    face centre on the boundary) are those of these centres. Raises
    ``FiPyInternalsError`` naming the FiPy version otherwise."""
    import fipy as fp
    version = getattr(fp, "__version__", "unknown")
    what = (f"FiPy {version}: the seepage mesh overrides FiPy's private Gmsh2D._calcCellCenters "
            f"(verified with FiPy {FIPY_VERIFIED}, the version pyproject pins)")
    expected = getattr(mesh, "_leakdem_centres", None)
    if expected is None:
        raise FiPyInternalsError(f"{what}, but FiPy never called it: its cell centres are not circumcentres")
    centres = np.asarray(mesh.cellCenters)
    if centres.shape != expected.shape or not np.allclose(centres, expected, rtol=rtol, atol=0.0):
        raise FiPyInternalsError(f"{what}, but FiPy's cellCenters differ from the circumcentres")
    try:
        have = np.asarray(mesh._cellDistances, dtype=float)
    except AttributeError as exc:
        raise FiPyInternalsError(f"{what}; its private _cellDistances is gone ({exc})") from None
    fcm = mesh.faceCellIDs
    c0 = np.asarray(np.ma.filled(fcm[0], -1))
    c1 = np.asarray(np.ma.filled(fcm[1], -1))
    other = np.where(c1 >= 0, expected[:, np.maximum(c1, 0)], np.asarray(mesh.faceCenters))
    d = other - expected[:, c0]
    want = np.hypot(d[0], d[1])
    if have.shape != want.shape or not np.allclose(have, want, rtol=rtol, atol=0.0):
        worst = float(np.max(np.abs(have - want) / want)) if have.shape == want.shape else float("nan")
        raise FiPyInternalsError(f"{what}, but the cell distances of its flux are not the circumcentre "
                                 f"distances (largest relative difference {worst:.3g})")


def load_fluid_mesh(msh_path):
    """Read a MSH 2.2 file into a :class:`FluidMesh`, checking that FiPy uses its
    circumcentre distances (``check_cell_distances``)."""
    mesh = _circumcentre_mesh_class()(str(msh_path))
    check_cell_distances(mesh)
    return FluidMesh(mesh)


class FluidMesh:
    """A FiPy triangle mesh plus the numpy geometry the coupling needs.

    Attributes
    ----------
    mesh : fipy.meshes.Gmsh2D
        The FiPy mesh (circumcentre cell centres).
    vertices : (nv, 2) ndarray
        Vertex coordinates (m).
    triangles : (nc, 3) ndarray
        Vertex indices per cell (for pictures and location).
    cell_centres : (nc, 2) ndarray
        Cell centres used by the scheme (m).
    cell_areas : (nc,) ndarray
        Cell areas (m^2).
    face_normals, face_lengths, face_centres
        Unit normals (oriented from FiPy's cell 0 to cell 1, outward on the
        boundary), lengths (m) and midpoints (m) of the faces.
    boundary : dict of str -> bool ndarray
        Face masks of the physical boundaries.
    regions : dict of str -> bool ndarray
        Cell masks of the physical surfaces (``fluid``; ``layer0``, ... of a box).
    locator : TriangleLocator
    """

    def __init__(self, mesh):
        self.mesh = mesh
        self.vertices = np.asarray(mesh.vertexCoords).T.copy()
        self.triangles = np.asarray(mesh._orderedCellVertexIDs).T.copy()
        self.cell_centres = np.asarray(mesh.cellCenters).T.copy()
        self.cell_areas = np.asarray(mesh.cellVolumes).copy()
        self.face_normals = np.asarray(mesh.faceNormals).T.copy()
        self.face_lengths = np.asarray(mesh._faceAreas).copy()
        self.face_centres = np.asarray(mesh.faceCenters).T.copy()
        fc = mesh.faceCellIDs
        self.face_cells = np.stack([np.ma.filled(fc[0], -1),
                                    np.ma.filled(fc[1], -1)], axis=1).astype(np.int64)
        self.exterior = np.asarray(mesh.exteriorFaces).copy()
        self.boundary = {name: np.asarray(mask).copy()
                         for name, mask in mesh.physicalFaces.items()}
        # Cell masks of the physical surfaces (a BoxGeometry's layers).
        self.regions = {name: np.asarray(mask).copy()
                        for name, mask in getattr(mesh, "physicalCells", {}).items()}
        self.n_centroid_cells = getattr(mesh, "_n_centroid_cells", 0)
        self.locator = TriangleLocator(self.vertices, self.triangles)
        self._gradient_operator = self._build_gradient_operator()

    @property
    def n_cells(self) -> int:
        return self.cell_areas.shape[0]

    def _build_gradient_operator(self):
        """Sparse map from face normal gradients to cell gradient vectors.

        For a cell P with faces f (length L_f, unit normal n_f, midpoint x_f),
        ``grad_P = (1/A_P) sum_f (x_f - x_P) (n_f . grad h)_f L_f``, which is
        exact for a uniform gradient on any polygon because
        ``sum_f (x_f - x_P) n_f^T L_f = A_P I`` with ``n_f`` the normal out of
        P.  FiPy orients ``n_f`` from cell 0 to cell 1, so the cell-1 side
        takes a minus sign.  No-flow faces carry a zero normal gradient and
        so honour the wall.
        """
        rows, cols, vals_x, vals_z = [], [], [], []
        faces = np.arange(self.face_cells.shape[0])
        for side in (0, 1):
            cell = self.face_cells[:, side]
            ok = cell >= 0
            f = faces[ok]
            c = cell[ok]
            w = (1.0 - 2.0 * side) * self.face_lengths[f] / self.cell_areas[c]
            d = self.face_centres[f] - self.cell_centres[c]
            rows.append(c)
            cols.append(f)
            vals_x.append(d[:, 0] * w)
            vals_z.append(d[:, 1] * w)
        rows = np.concatenate(rows)
        cols = np.concatenate(cols)
        shape = (self.n_cells, self.face_cells.shape[0])
        gx = sp.csr_matrix((np.concatenate(vals_x), (rows, cols)), shape=shape)
        gz = sp.csr_matrix((np.concatenate(vals_z), (rows, cols)), shape=shape)
        return gx, gz

    def cell_gradient(self, normal_grad):
        """Cell gradients (nc, 2) from face normal gradients (nf,)."""
        gx, gz = self._gradient_operator
        return np.stack([gx @ normal_grad, gz @ normal_grad], axis=1)


class DarcySolver:
    """Steady ``div(K grad h) = 0`` with fixed heads on named boundaries.

    Parameters
    ----------
    fluid : FluidMesh
    fixed_heads : dict of str -> float or (nf,) array
        Head (m) imposed on each named physical boundary (or on a face mask
        given as a bool array under any key); every other face is no-flow.
    solver : {"lu", "cg-amg"}
        Linear solver (see module doc).
    tolerance : float
        Relative residual ``|b - A h| / |b|`` required.
    max_iterations : int
        Iteration cap for the Krylov solver.
    layers : sequence of (z_bottom, z_top, multiplier), optional
        A prescribed layered conductivity multiplying ``K``: the face conductivity is
        the harmonic mean of the cell values times the layers' face multiplier, and
        :attr:`cell_multiplier` their area-weighted cell mean (see :mod:`.layers`).
    fixed_fluxes : dict of str -> float, optional
        Darcy flux (m/s) *into* the domain imposed on each named boundary (a
        velocity inlet: ``-K n . grad h = -q`` with ``n`` the outward normal),
        added to the right-hand side face by face, so the inflow is exactly
        ``q`` times the boundary length whatever the conductivity.
    """

    def __init__(self, fluid, fixed_heads, solver="lu", tolerance=1e-10,
                 max_iterations=2000, layers=None, fixed_fluxes=None):
        import fipy as fp

        self.fluid = fluid
        self.tolerance = float(tolerance)
        self.solver_name = solver
        mesh = fluid.mesh
        self.h = fp.CellVariable(mesh=mesh, name="head", value=0.0)
        self._fixed = np.zeros(fluid.face_cells.shape[0], dtype=bool)
        fc = fluid.face_centres
        for key, value in fixed_heads.items():
            mask = fluid.boundary[key] if isinstance(key, str) else None
            if mask is None:
                raise KeyError(key)
            self._fixed |= mask
            if np.ndim(value):
                value = np.asarray(value, dtype=float)
                if value.shape != (fc.shape[0],):
                    raise ValueError(f"head array for {key!r} needs one value per face")
            else:
                value = float(value)
            self.h.constrain(value, where=mask)
        if not self._fixed.any():
            raise ValueError("Darcy problem needs at least one fixed-head face")
        self.K = fp.CellVariable(mesh=mesh, name="K", value=1.0)
        self._Kf = self.K.harmonicFaceValue
        self.cell_multiplier = None
        if layers:
            from .layers import layered_face_multiplier, layered_multiplier
            self.cell_multiplier = layered_multiplier(fluid.vertices, fluid.triangles, layers)
            self._Mf = fp.FaceVariable(mesh=mesh, value=layered_face_multiplier(fluid, layers))
            self._Kf = self._Kf * self._Mf
        self._eq = fp.DiffusionTerm(coeff=self._Kf)
        # Flux faces: q_f (m/s, inward) per face; the source term is div(q_f n) over the
        # boundary cells, rescaled with K at each solve (see ``solve``).
        self._q_in = np.zeros(fc.shape[0])
        self._flux_faces = np.zeros(fc.shape[0], dtype=bool)
        for key, value in (fixed_fluxes or {}).items():
            mask = fluid.boundary[key]
            if (mask & self._fixed).any():
                raise ValueError(f"boundary {key!r} has both a fixed head and a fixed flux")
            self._flux_faces |= mask
            self._q_in[mask] = float(value)
        self._q_face = None
        if self._flux_faces.any():
            self._q_face = fp.FaceVariable(mesh=mesh, rank=1, value=0.0)
            self._eq = self._eq + self._q_face.divergence
        # Keep the assembled system so the residual can be checked.
        self._eq.cacheMatrix()
        self._eq.cacheRHSvector()
        if solver == "lu":
            from fipy.solvers.scipy import LinearLUSolver
            self._solver = LinearLUSolver(tolerance=self.tolerance, iterations=10)
        elif solver == "cg-amg":
            from fipy.solvers.scipy import LinearCGSolver
            from fipy.solvers.pyAMG.preconditioners import (
                SmoothedAggregationPreconditioner)
            self._solver = LinearCGSolver(
                tolerance=self.tolerance, iterations=int(max_iterations),
                precon=SmoothedAggregationPreconditioner())
        else:
            raise ValueError(f"seepage.solver = {solver!r}; allowed: 'lu', 'cg-amg'")
        self.k_scale = 1.0
        self.last_residual = np.nan
        self.last_iterations = 0

    def solve(self, K):
        """Solve for the head with cell conductivities ``K`` (m/s).

        ``K`` is divided by its geometric mean before the solve (the head does
        not depend on a uniform factor; this keeps the matrix near unit
        scale); fluxes are scaled back.

        Returns
        -------
        (nc,) ndarray
            Cell heads (m).
        """
        K = np.asarray(K, dtype=float)
        if K.shape != (self.fluid.n_cells,) or not np.all(np.isfinite(K)) or K.min() <= 0:
            raise ValueError("K must be finite, positive and one value per cell")
        self.k_scale = float(np.exp(np.mean(np.log(K))))
        self.K.setValue(K / self.k_scale)
        if self._q_face is not None:  # the flux scales with K: K h' = q / k_scale
            self._q_face.setValue(np.asarray(self.fluid.mesh.faceNormals) * self._q_in / self.k_scale)
        # Start every solve from the same guess: FiPy's solvers refine from the current
        # value, and a restarted run must reproduce the uninterrupted one bit for bit.
        self.h.setValue(0.0)
        self._eq.solve(var=self.h, solver=self._solver)
        self._check_convergence()
        return np.asarray(self.h.value).copy()

    def _check_convergence(self):
        # FiPy keeps the matrix and RHS of the last solve on the equation.
        L = self._eq.matrix
        b = np.asarray(self._eq.RHSvector)
        A = L.matrix if hasattr(L, "matrix") else L
        A = sp.csr_matrix(A)
        x = np.asarray(self.h.value)
        bnorm = np.linalg.norm(b)
        res = np.linalg.norm(b - A @ x) / (bnorm if bnorm > 0 else 1.0)
        self.last_residual = float(res)
        conv = getattr(self._solver, "convergence", None)
        self.last_iterations = int(getattr(conv, "iterations", 0) or 0)
        if not np.isfinite(res) or res > max(self.tolerance, 1e-13) * 10.0:
            raise SeepageSolveError(
                f"Darcy solve ({self.solver_name}) did not converge: relative "
                f"residual {res:.3e} > tolerance {self.tolerance:.1e}")

    def face_normal_gradient(self):
        """``n_f . grad h`` on every face (1/1, i.e. m/m), from ``h.faceGrad``.

        Zero on no-flow faces; FiPy's normal component is the two-point
        difference used by the scheme itself, so fluxes built from it balance
        to solver precision.
        """
        g = np.asarray(self.h.faceGrad.value)            # (2, nf)
        gn = np.sum(g * self.fluid.face_normals.T, axis=0)
        gn[self.fluid.exterior & ~self._fixed] = 0.0
        if self._flux_faces.any():  # the imposed flux: n . grad h = q_in / K_f
            f = self._flux_faces
            gn[f] = self._q_in[f] / self.face_conductivity()[f]
        return gn

    def face_conductivity(self):
        """Harmonic-mean face conductivity (m/s)."""
        return np.asarray(self._Kf.value) * self.k_scale

    def boundary_flux(self, name_or_mask):
        """Outward volumetric flux through a boundary (m^3/s per m thickness).

        ``q_n = -K_f n_f . grad h`` summed with face lengths; FiPy's exterior
        face normals point out of the domain.
        """
        mask = (self.fluid.boundary[name_or_mask] if isinstance(name_or_mask, str)
                else np.asarray(name_or_mask, dtype=bool))
        q = -self.face_conductivity() * self.face_normal_gradient()
        return float(np.sum(q[mask] * self.fluid.face_lengths[mask]))
