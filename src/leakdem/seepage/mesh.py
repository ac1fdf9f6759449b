"""Fluid mesh of the saturated zone, built with the gmsh Python API.

The domain is the box ``[0, width] x [0, z_top]`` (``z_top = min(gwl, height)``)
minus the pipe disk.  The pipe circle is split into the defect arc (the
opening of chord width ``W`` at the crown) and the rest of the pipe wall.
Physical groups: curves ``top``, ``walls``, ``pipe``, ``defect``; surface
``fluid``.  The mesh is written in MSH 2.2 (the only version FiPy 4 reads)
and cached on disk under a hash of its geometry parameters.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import threading
from dataclasses import dataclass
from pathlib import Path

__all__ = ["MeshGeometry", "build_mesh_file", "mesh_hash"]

# gmsh is a process-global singleton; serialise all use of it.
_GMSH_LOCK = threading.Lock()
# Bumped when the meshing recipe changes, so stale cache entries are not reused.
_RECIPE_VERSION = 1


@dataclass(frozen=True)
class MeshGeometry:
    """Geometry and sizing of the fluid mesh (all lengths in m).

    Parameters
    ----------
    width, z_top : float
        Box width and top of the saturated zone (m).
    xc, zc, rp : float
        Pipe centre and outer radius (m).
    defect_width : float
        Chord width ``W`` of the opening at the crown (m).
    h_far, h_defect : float
        Target element size far from and at the defect (m).
    refine_radius : float
        Distance from the defect over which the size grows from
        ``h_defect`` to ``h_far`` (m).
    """

    width: float
    z_top: float
    xc: float
    zc: float
    rp: float
    defect_width: float
    h_far: float
    h_defect: float
    refine_radius: float

    @property
    def half_angle(self) -> float:
        """Half the angle subtended by the defect at the pipe centre (rad)."""
        return math.asin(self.defect_width / (2.0 * self.rp))

    @property
    def defect_elevation(self) -> float:
        """Elevation of the defect's chord (m): the z of its two end points.

        The zero-pressure condition is imposed at the opening itself, so the
        head there is the elevation of the opening plane ``zc + Rp cos(a)``
        (a = half angle), within ``Rp (1 - cos a)`` (< 6 mm for W = 0.15 m)
        of the crown.
        """
        return self.zc + self.rp * math.cos(self.half_angle)


def mesh_hash(geom: MeshGeometry) -> str:
    """Stable short hash of the geometry and the meshing recipe."""
    payload = dict(geom.__dict__, recipe=_RECIPE_VERSION)
    text = json.dumps({k: repr(float(v)) if isinstance(v, float) else v
                       for k, v in sorted(payload.items())})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def build_mesh_file(geom: MeshGeometry, cache_dir: str | os.PathLike) -> Path:
    """Return the path of the MSH 2.2 file for ``geom``, meshing if not cached.

    Parameters
    ----------
    geom : MeshGeometry
        Geometry and sizing.
    cache_dir : path-like
        Directory for cached meshes; created if missing.

    Returns
    -------
    pathlib.Path
        Path to ``seepage_<hash>.msh``.
    """
    cache = Path(cache_dir)
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"seepage_{mesh_hash(geom)}.msh"
    if path.exists() and path.stat().st_size > 0:
        return path
    tmp = path.with_suffix(f".{os.getpid()}.tmp.msh")
    _mesh_with_gmsh(geom, tmp)
    os.replace(tmp, path)  # atomic: a concurrent reader never sees half a file
    return path


def _mesh_with_gmsh(g: MeshGeometry, out: Path) -> None:
    import gmsh

    with _GMSH_LOCK:
        own = not gmsh.isInitialized()
        if own:
            # interruptible=False: gmsh must not install a SIGINT handler.
            gmsh.initialize(readConfigFiles=False, interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.add(f"seepage_{out.stem}")
            _build_geometry(gmsh, g)
            gmsh.model.mesh.generate(2)
            gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
            gmsh.option.setNumber("Mesh.SaveAll", 0)
            gmsh.write(str(out))
            gmsh.model.remove()
        finally:
            if own:
                gmsh.finalize()


def _build_geometry(gmsh, g: MeshGeometry) -> None:
    geo = gmsh.model.geo
    a = g.half_angle
    # Outer box, counter-clockwise from the origin.
    p0 = geo.addPoint(0.0, 0.0, 0.0, g.h_far)
    p1 = geo.addPoint(g.width, 0.0, 0.0, g.h_far)
    p2 = geo.addPoint(g.width, g.z_top, 0.0, g.h_far)
    p3 = geo.addPoint(0.0, g.z_top, 0.0, g.h_far)
    bottom = geo.addLine(p0, p1)
    right = geo.addLine(p1, p2)
    top = geo.addLine(p2, p3)
    left = geo.addLine(p3, p0)
    outer = geo.addCurveLoop([bottom, right, top, left])

    # Pipe circle: defect arc between 90 +- a deg, the rest split into two
    # arcs (gmsh circle arcs must subtend less than pi).
    c = geo.addPoint(g.xc, g.zc, 0.0, g.h_defect)

    def on_circle(theta):
        return geo.addPoint(g.xc + g.rp * math.cos(theta),
                            g.zc + g.rp * math.sin(theta), 0.0, g.h_defect)

    q_right = on_circle(0.5 * math.pi - a)   # defect end, right
    q_left = on_circle(0.5 * math.pi + a)    # defect end, left
    q_bottom = on_circle(1.5 * math.pi)      # pipe invert
    defect = geo.addCircleArc(q_right, c, q_left)
    pipe_a = geo.addCircleArc(q_left, c, q_bottom)
    pipe_b = geo.addCircleArc(q_bottom, c, q_right)
    hole = geo.addCurveLoop([defect, pipe_a, pipe_b])
    surf = geo.addPlaneSurface([outer, hole])
    geo.synchronize()

    model = gmsh.model
    model.addPhysicalGroup(1, [top], name="top")
    model.addPhysicalGroup(1, [left, right, bottom], name="walls")
    model.addPhysicalGroup(1, [pipe_a, pipe_b], name="pipe")
    model.addPhysicalGroup(1, [defect], name="defect")
    model.addPhysicalGroup(2, [surf], name="fluid")

    # Size field: h_defect within W/2 of the defect, growing linearly to h_far
    # over refine_radius.
    f = model.mesh.field
    dist = f.add("Distance")
    f.setNumbers(dist, "CurvesList", [defect])
    f.setNumber(dist, "Sampling", 100)
    thr = f.add("Threshold")
    f.setNumber(thr, "InField", dist)
    f.setNumber(thr, "SizeMin", g.h_defect)
    f.setNumber(thr, "SizeMax", g.h_far)
    f.setNumber(thr, "DistMin", 0.5 * g.defect_width)
    f.setNumber(thr, "DistMax", 0.5 * g.defect_width + g.refine_radius)
    f.setAsBackgroundMesh(thr)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay: well-shaped triangles
    gmsh.option.setNumber("Mesh.RandomFactor", 1e-9)
