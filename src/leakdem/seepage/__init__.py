"""Seepage: steady Darcy flow in the saturated sand and its force on particles.

Importing this package puts ``sys.prefix/bin`` first on ``PATH`` (FiPy checks
``gmsh --version`` when it reads a mesh).  FiPy and gmsh themselves are
imported only when a mesh is built or a solve is needed, so an inactive
coupling (no water above the pipe crown) never loads them.
"""
from . import _fipy_env  # noqa: F401
from .permeability import kozeny_carman
from .porosity import cell_porosity, disk_areas
from .coupling import SeepageCoupling, SeepageParamError, SeepageParams
from .plot import plot_flow_field

__all__ = ["SeepageParams", "SeepageParamError", "SeepageCoupling", "kozeny_carman",
           "cell_porosity", "disk_areas", "plot_flow_field"]
