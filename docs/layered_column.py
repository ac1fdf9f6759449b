"""A seepage scene of your own, without the pipe: a two-layer column under a flux inlet.

A 1 m x 2 m column, K = 1e-4 m/s below z = 0.7 m and 1e-3 m/s above it, a Darcy flux of
2e-5 m/s entering through the top and a fixed head h = 0 at the bottom. The head gradient
in each layer is q / K (Darcy, series layers); the outflow equals the inflow.

    python docs/layered_column.py
"""
import tempfile

import numpy as np

from leakdem.seepage.darcy import DarcySolver, load_fluid_mesh
from leakdem.seepage.mesh import BoxGeometry, build_mesh_file

Q = 2e-5                                                      # m/s into the top
geom = BoxGeometry(width=1.0, height=2.0, h=0.05, interfaces=(0.7,))   # m; layers layer0, layer1
fl = load_fluid_mesh(build_mesh_file(geom, tempfile.mkdtemp()))
K = np.where(fl.regions["layer1"], 1e-3, 1e-4)                # m/s per cell, by tagged layer
s = DarcySolver(fl, {"bottom": 0.0}, fixed_fluxes={"top": Q})  # heads (m); inflows (m/s)
s.solve(K)
grad = fl.cell_gradient(s.face_normal_gradient())[:, 1]
for name, k in (("layer0", 1e-4), ("layer1", 1e-3)):
    print(f"{name}: median dh/dz {np.median(grad[fl.regions[name]]):.4g}, q / K {Q / k:.4g}")
print(f"inflow {-s.boundary_flux('top'):.6g} m2/s, outflow {s.boundary_flux('bottom'):.6g} m2/s")
