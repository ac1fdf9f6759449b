import math

import numpy as np

from leakdem.seepage.darcy import load_fluid_mesh
from leakdem.seepage.mesh import MeshGeometry, build_mesh_file, mesh_hash


def case_geometry(**kw):
    base = dict(width=8.0, z_top=4.0, xc=4.0, zc=1.0, rp=0.5, defect_width=0.15,
                h_far=0.1, h_defect=0.03, refine_radius=1.0)
    base.update(kw)
    return MeshGeometry(**base)


def test_case_mesh_boundaries_and_refinement(mesh_cache):
    g = case_geometry()
    path = build_mesh_file(g, mesh_cache)
    assert path.read_text()[:30].startswith("$MeshFormat\n2.2")
    fl = load_fluid_mesh(path)
    assert set(fl.boundary) >= {"top", "walls", "pipe", "defect"}
    L, fc = fl.face_lengths, fl.face_centres
    b = fl.boundary
    # boundary lengths: top = width, walls = 2 z_top + width, pipe + defect = circle
    assert np.isclose(L[b["top"]].sum(), 8.0, rtol=1e-12)
    assert np.isclose(L[b["walls"]].sum(), 16.0, rtol=1e-12)
    a = math.asin(0.15 / 1.0)
    arc = 2 * 0.5 * a
    assert np.isclose(L[b["defect"]].sum(), arc, rtol=2e-3)        # chords vs arc
    assert np.isclose(L[b["pipe"]].sum(), 2 * math.pi * 0.5 - arc, rtol=2e-3)
    # the defect is the arc between 90 +- asin(W/2Rp) degrees
    ang = np.degrees(np.arctan2(fc[b["defect"], 1] - 1.0, fc[b["defect"], 0] - 4.0))
    assert np.all(np.abs(ang - 90.0) < np.degrees(a))
    # refined toward the defect
    assert L[b["defect"]].mean() < 0.045 and L[b["top"]].mean() > 0.07
    # area = box - disk (polygonal disk)
    assert np.isclose(fl.cell_areas.sum(), 32.0 - math.pi * 0.25, rtol=1e-3)
    assert fl.n_centroid_cells == 0


def test_mesh_cache_by_geometry_hash(mesh_cache):
    g = case_geometry(h_far=0.2, h_defect=0.05)
    p1 = build_mesh_file(g, mesh_cache)
    t1 = p1.stat().st_mtime_ns
    p2 = build_mesh_file(g, mesh_cache)
    assert p1 == p2 and p2.stat().st_mtime_ns == t1   # reused, not re-meshed
    g2 = case_geometry(h_far=0.2, h_defect=0.05, defect_width=0.17)
    assert mesh_hash(g2) != mesh_hash(g)
    assert build_mesh_file(g2, mesh_cache) != p1


def test_gwl_below_box_top_cuts_the_domain(mesh_cache):
    g = case_geometry(z_top=3.0, h_far=0.2, h_defect=0.05)
    fl = load_fluid_mesh(build_mesh_file(g, mesh_cache))
    assert np.isclose(fl.vertices[:, 1].max(), 3.0)
    assert np.allclose(fl.face_centres[fl.boundary["top"], 1], 3.0)
