"""The studies beside the reproduction, in one registry: what each reads, how it runs, the
run outputs it writes and the manual page that shows them.

``leakdem study NAME`` runs one (its Snakemake target or its command), ``leakdem study
--list`` lists them, ``leakdem study --collect`` copies every finished run output into
``docs/runs/`` (``make docs-figures``); the manual's list of run outputs and its test read
the same registry (:data:`STUDIES`), so a new study is one entry here.
"""
from .registry import STUDIES, RunOutput, Study, collect, run_outputs, study

__all__ = ["STUDIES", "RunOutput", "Study", "collect", "run_outputs", "study"]
