import numpy as np
import pytest


@pytest.fixture(scope="session")
def mesh_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("seepage_mesh")


def hex_packing(width=8.0, height=4.0, xc=4.0, zc=1.0, rp=0.5, seed=0):
    """Jittered hexagonal fill of the box outside the pipe (2D porosity ~0.14)."""
    rng = np.random.default_rng(seed)
    d = 0.0155
    xs, zs = [], []
    for j, zz in enumerate(np.arange(0.008, height, d * np.sqrt(3) / 2)):
        xx = np.arange(0.008 + (j % 2) * d / 2, width, d)
        xs.append(xx)
        zs.append(np.full_like(xx, zz))
    x, z = np.concatenate(xs), np.concatenate(zs)
    keep = np.hypot(x - xc, z - zc) > rp + 0.008
    x, z = x[keep], z[keep]
    r = rng.uniform(0.006, 0.009, x.size)
    x = x + rng.uniform(-5e-4, 5e-4, x.size)
    z = z + rng.uniform(-5e-4, 5e-4, x.size)
    return x, z, r


@pytest.fixture(scope="session")
def hex_fill():
    """``hex_packing`` itself, for tests that fill boxes of their own (the module name
    conftest is shared with other test folders, so it is not imported by name)."""
    return hex_packing


@pytest.fixture(scope="session")
def packing():
    """The default jittered hexagonal packing of the case box (x, z, r)."""
    return hex_packing()
