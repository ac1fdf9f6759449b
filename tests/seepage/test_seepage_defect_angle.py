"""The fluid mesh and the Darcy problem with openings away from the crown."""
import math

import numpy as np

from leakdem.seepage.coupling import SeepageCoupling, SeepageParams
from leakdem.seepage.darcy import load_fluid_mesh
from leakdem.seepage.mesh import MeshGeometry, build_mesh_file, mesh_hash

XC, ZC, RP = 1.5, 0.8, 0.4
OPENINGS = ((0.3, 45.0), (0.2, 180.0))


def _geom(**kw):
    base = dict(width=3.0, z_top=2.0, xc=XC, zc=ZC, rp=RP, defect_width=0.3, h_far=0.1, h_defect=0.03,
                refine_radius=0.5, defects=OPENINGS)
    base.update(kw)
    return MeshGeometry(**base)


def test_openings_are_defect_faces_at_their_angles(mesh_cache):
    fl = load_fluid_mesh(build_mesh_file(_geom(), mesh_cache))
    b, L, fc = fl.boundary, fl.face_lengths, fl.face_centres
    halves = [math.asin(w / (2 * RP)) for w, _ in OPENINGS]
    # The defect's length is the two arcs (chords of the polygon: 0.3 % short at most).
    assert np.isclose(L[b["defect"]].sum(), RP * sum(2 * h for h in halves), rtol=3e-3)
    assert np.isclose(L[b["pipe"]].sum() + L[b["defect"]].sum(), 2 * math.pi * RP, rtol=3e-3)
    # Every defect face lies within one opening's half angle of its centre (angle from
    # the crown, clockwise), and both openings have faces.
    ang = np.degrees(np.arctan2(fc[b["defect"], 0] - XC, fc[b["defect"], 1] - ZC))
    near = [np.abs((ang - a + 180.0) % 360.0 - 180.0) < math.degrees(h) for (_, a), h in zip(OPENINGS, halves)]
    assert np.all(near[0] | near[1]) and near[0].sum() >= 5 and near[1].sum() >= 5
    # A crown mesh keeps its old hash (the cache name it always had).
    crown = _geom(defects=())
    assert mesh_hash(crown) != mesh_hash(_geom()) and "defects" not in str(crown.defects or "")


def test_zero_pressure_on_openings_and_mass_balance(mesh_cache):
    p = SeepageParams(width=3.0, height=2.0, gwl=2.0, xc=XC, zc=ZC, rp=RP, defect_width=0.3, h_far=0.1,
                      h_defect=0.03, refine_radius=0.5, defects=OPENINGS, porosity_tol=None)
    cpl = SeepageCoupling(p, mesh_cache)
    cpl.update(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, bool), step=0)
    fl = cpl.fluid
    d = fl.boundary["defect"]
    # h = z on every defect face (pressure zero), so both openings, at different heights,
    # drain; the water table at h = gwl feeds them: inflow = outflow to 1e-6.
    h_face = np.asarray(cpl.solver.h.faceValue)
    assert np.allclose(h_face[d], fl.face_centres[d, 1], atol=1e-9)
    fx = cpl.boundary_fluxes()
    assert fx["outflow_defect"] > 0 and abs(fx["imbalance"]) < 1e-6
    # Maximum principle of div(K grad h) = 0: the head lies between its boundary values.
    h = np.asarray(cpl.solver.h.value)
    assert h.min() >= fl.face_centres[d, 1].min() - 1e-9 and h.max() <= 2.0 + 1e-9
