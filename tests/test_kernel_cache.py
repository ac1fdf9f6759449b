"""Compiled kernels cannot be stale: numba keys a cached kernel by its own file's
timestamp and size only, so a kernel that inlines a function of another file
(``simulation._closest`` inlines ``geometry.closest_point``) would keep running the old
code after an edit of that other file alone. leakdem points numba's cache at a folder
named by a digest of every kernel source (``leakdem._kernel_cache``), so any edit of
them compiles afresh.

The test copies the package to a temporary folder, runs the kernel in a fresh process,
edits the copy's ``geometry.py`` only (the closest point of a segment moves 1 m along x)
and runs it again in another fresh process: the new code must run.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "leakdem"

# A segment from (0, 0) to (1, 0); the closest point to (0.5, 1.0) is (0.5, 0.0).
PROBE = """
import json, numpy as np
from leakdem.dem.simulation import _closest
cx, cz = _closest(0, np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), 0.5, 1.0)
st = _closest.stats
print(json.dumps({"cx": cx, "cz": cz, "hits": sum(st.cache_hits.values()),
                  "misses": sum(st.cache_misses.values()), "cache_path": st.cache_path}))
"""

OLD = "        return g[0] + s * ex, g[1] + s * ez\n"
NEW = "        return g[0] + s * ex + 1.0, g[1] + s * ez\n"


def _copy_package(dest: Path) -> Path:
    shutil.copytree(SRC, dest / "leakdem", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return dest


def _probe(pkg: Path, cache: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(pkg), NUMBA_CACHE_DIR=str(cache))
    proc = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True,
                          timeout=120, cwd=pkg)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_an_edit_of_an_inlined_function_alone_recompiles(tmp_path):
    pkg = _copy_package(tmp_path / "pkg")
    cache = tmp_path / "numba-cache"
    first = _probe(pkg, cache)
    assert (first["cx"], first["cz"]) == (0.5, 0.0)
    again = _probe(pkg, cache)  # unchanged sources: the cached kernel is loaded, not compiled
    assert (again["cx"], again["hits"], again["misses"]) == (0.5, 1, 0)
    geometry = pkg / "leakdem" / "dem" / "geometry.py"
    text = geometry.read_text()
    assert text.count(OLD) == 1
    geometry.write_text(text.replace(OLD, NEW))  # simulation.py, the kernel's own file, is untouched
    edited = _probe(pkg, cache)
    assert (edited["cx"], edited["cz"]) == (1.5, 0.0), f"the old geometry ran: {edited}"
    assert edited["misses"] == 1 and edited["cache_path"] != first["cache_path"]
    # Both digests' folders lie under the given NUMBA_CACHE_DIR.
    assert Path(first["cache_path"]).is_relative_to(cache) and Path(edited["cache_path"]).is_relative_to(cache)


def test_the_digest_covers_every_numba_source():
    from leakdem import _kernel_cache as kc
    files = {p.relative_to(SRC).as_posix() for p in kc.kernel_sources()}
    numba_files = {p.relative_to(SRC).as_posix() for p in SRC.rglob("*.py")
                   if "njit" in p.read_text() or "@nb.jit" in p.read_text()}
    assert numba_files <= files, numba_files - files
    assert {p.relative_to(SRC).as_posix() for p in (SRC / "dem").glob("*.py")} <= files
    assert {"seepage/kernel.py", "seepage/locate.py", "measure/stress.py", "measure/porosity.py"} <= files
    assert len(kc.DIGEST) == 16 and int(kc.DIGEST, 16) >= 0


def test_the_cache_folder_follows_the_parent(tmp_path, monkeypatch):
    from leakdem import _kernel_cache as kc
    assert kc.cache_parent({"NUMBA_CACHE_DIR": str(tmp_path)}) == tmp_path
    # A folder this module chose (inherited by a child process) is not nested again.
    assert kc.cache_parent({"NUMBA_CACHE_DIR": str(tmp_path / f"kernels-{kc.DIGEST}")}) == tmp_path
    assert kc.cache_parent({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "leakdem" / "numba"
    home = kc.cache_parent({"HOME": str(tmp_path)})
    assert home == tmp_path / ".cache" / "leakdem" / "numba"


def test_old_digests_are_pruned(tmp_path):
    from leakdem import _kernel_cache as kc
    now = 1.0e9
    for k in range(8):
        d = tmp_path / f"kernels-{k:016x}"
        d.mkdir()
        age_days = 100 if k < 6 else 1
        os.utime(d, (now - age_days * 86400, now - age_days * 86400 + k))
    (tmp_path / "not-ours").mkdir()
    os.utime(tmp_path / "not-ours", (0, 0))
    kc.prune(tmp_path, keep=4, max_age_days=30, now=now)
    left = sorted(p.name for p in tmp_path.iterdir())
    # The 4 newest stay (two of them old), the rest older than 30 days go; others' folders stay.
    assert left == ["kernels-0000000000000004", "kernels-0000000000000005", "kernels-0000000000000006",
                    "kernels-0000000000000007", "not-ours"]


def test_every_artefact_records_the_digest(tmp_path):
    from leakdem import _kernel_cache as kc
    from leakdem.io import provenance
    p = provenance({"a": 1}, 3)
    assert p["kernel_digest"] == kc.DIGEST and "git_revision" in p
