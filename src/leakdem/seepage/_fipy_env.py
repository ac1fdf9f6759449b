"""Put the environment's ``bin/`` first on PATH before FiPy is imported.

FiPy runs ``gmsh --version`` even to read a ``.msh`` file; in a virtual
environment the ``gmsh`` executable is ``sys.prefix/bin/gmsh``.
"""
import os
import sys

_bin = os.path.join(sys.prefix, "bin")
if _bin not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = _bin + os.pathsep + os.environ.get("PATH", "")
