"""Figures, the claims table and the report, built from the workflow's artefacts.

Nothing here runs a simulation: every number comes from the HDF5 artefacts (bed,
shear, cases) and the workflow's benchmark files.
"""
