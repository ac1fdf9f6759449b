"""leakdem: open 2D CFD-DEM of sand eroding into a defective buried pipe."""

__version__ = "0.1.0"
