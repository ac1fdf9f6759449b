"""Suite-wide settings for parallel runs (``make test`` runs the suite on pytest-xdist).

Each xdist worker is its own process, so every worker runs numba's kernels on one thread:
two workers on two cores then share nothing, whereas two workers each spinning two OpenMP
threads lose most of their speed. The tests of thread-count determinism set the count
they compare explicitly (``numba.set_num_threads``), up to ``NUMBA_NUM_THREADS``.

Tests that share an expensive session fixture of their folder (a generated bed, a run
case) are kept on one worker, and every other test file on one worker, so that no module
or session fixture is built twice (``--dist loadgroup``).
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
# Folders whose conftest builds a session fixture worth computing once.
SHARED_SESSION_FIXTURES = {"export", "stability"}


def pytest_configure(config):
    if os.environ.get("PYTEST_XDIST_WORKER"):
        import numba
        numba.set_num_threads(1)


def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        rel = Path(str(item.fspath)).resolve().relative_to(TESTS)
        group = rel.parts[0] if rel.parts[0] in SHARED_SESSION_FIXTURES else rel.as_posix()
        item.add_marker(pytest.mark.xdist_group(group))
