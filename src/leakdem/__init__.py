"""leakdem: open 2D CFD-DEM of sand eroding into a defective buried pipe."""

__version__ = "0.1.0"

# Before any module with a cached numba kernel: the compiled kernels are kept in a folder
# named by a digest of their sources, so an edited source is never run stale.
from . import _kernel_cache  # noqa: E402,F401
