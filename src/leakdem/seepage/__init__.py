"""Seepage: steady Darcy flow in the saturated sand and its force on particles.

Importing this package puts ``sys.prefix/bin`` first on ``PATH`` (FiPy checks
``gmsh --version`` when it reads a mesh).  FiPy and gmsh themselves are
imported only when a mesh is built or a solve is needed, so an inactive
coupling (no water above the pipe crown) never loads them.
"""
from . import _fipy_env  # noqa: F401
from .permeability import kozeny_carman
from .porosity import cell_porosity, disk_areas
from .coupling import SeepageParams, SeepageCoupling

__all__ = ["SeepageParams", "SeepageCoupling", "kozeny_carman",
           "cell_porosity", "disk_areas"]
