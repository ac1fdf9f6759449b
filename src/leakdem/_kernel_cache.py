"""Where numba keeps the compiled kernels: a folder per digest of the kernel sources.

numba's ``cache=True`` keys a cached kernel by the timestamp and size of the file that
defines it, nothing else. The engine's kernels inline functions of other files
(``geometry.closest_point``, the contact laws of ``law.py``) and freeze the constants of
others, so after an edit of one of those files alone numba would go on loading the old
machine code. Here the cache folder is named by a digest of every file numba code can
read: all of ``dem/`` and every module of the package that defines a numba function (the
seepage and measurement kernels among them). Any edit of those gives a new digest, a new,
empty folder and a fresh compilation; going back to earlier sources finds their folder
again.

The folder is ``<parent>/kernels-<digest>``, the parent being ``$NUMBA_CACHE_DIR`` when
set, else ``$XDG_CACHE_HOME/leakdem/numba``, else ``~/.cache/leakdem/numba``. It is
chosen when ``leakdem`` is imported, before any module with a cached kernel, and handed
to numba through ``NUMBA_CACHE_DIR`` (so that child processes agree: a child that
inherits a ``.../kernels-<digest>`` folder takes its parent as its own). When the parent
cannot be written, a folder in the system's temporary directory is used. Folders of
other digests unused for ``MAX_AGE_DAYS`` days are removed, the ``KEEP`` most recently
used always kept.

``DIGEST`` (16 hex digits) is recorded in every artefact and checkpoint beside the git
revision (``leakdem.io.provenance``).
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
PREFIX = "kernels-"
_FOLDER = re.compile(r"^kernels-[0-9a-f]{16}$")
# A module defines numba code when it uses one of numba's compiling decorators.
_NUMBA_CODE = re.compile(r"\b(njit|jit|vectorize|guvectorize|stencil|cfunc|jit_module)\b")
KEEP = 4
MAX_AGE_DAYS = 30


def kernel_sources(root: Path = PACKAGE) -> list[Path]:
    """Every file of the package compiled code can depend on: all of ``dem/`` and each
    other module that imports numba and uses one of its compiling decorators."""
    out = set(root.joinpath("dem").glob("*.py"))
    for path in root.rglob("*.py"):
        if "__pycache__" in path.parts or path in out:
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if "numba" in text and _NUMBA_CODE.search(text):
            out.add(path)
    return sorted(out)


def files_digest(paths, root: Path) -> str:
    """sha256 over the path relative to ``root`` and the bytes of every file (16 hex)."""
    h = hashlib.sha256()
    for path in paths:
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def source_digest(root: Path = PACKAGE) -> str:
    """The digest of every ``kernel_sources`` file."""
    return files_digest(kernel_sources(root), root)


def cache_parent(environ=None) -> Path:
    """The folder the digest folders go in (see the module docstring)."""
    env = os.environ if environ is None else environ
    given = env.get("NUMBA_CACHE_DIR")
    if given:
        p = Path(given).expanduser()
        return p.parent if _FOLDER.match(p.name) else p
    if env.get("XDG_CACHE_HOME"):
        return Path(env["XDG_CACHE_HOME"]).expanduser() / "leakdem" / "numba"
    home = env.get("HOME") or os.path.expanduser("~")
    return Path(home) / ".cache" / "leakdem" / "numba"


def _usable(folder: Path) -> bool:
    """Whether ``folder`` exists or can be made, and a file can be created in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe-", dir=folder)
        os.close(fd)
        os.remove(probe)
        return True
    except OSError:
        return False


def prune(parent: Path, keep: int = KEEP, max_age_days: float = MAX_AGE_DAYS, now: float | None = None,
          current: Path | None = None) -> list[Path]:
    """Remove the digest folders under ``parent`` unused for ``max_age_days`` days, the
    ``keep`` most recently used and ``current`` always kept; other folders are never
    touched. Returns what was removed (errors are ignored: another process may be
    pruning too)."""
    now = time.time() if now is None else now
    try:
        folders = [p for p in Path(parent).iterdir() if p.is_dir() and _FOLDER.match(p.name)]
    except OSError:
        return []

    def used(p):
        try:
            return p.stat().st_mtime
        except OSError:
            return now

    folders.sort(key=used, reverse=True)
    removed = []
    for p in folders[keep:]:
        if current is not None and p == current:
            continue
        if now - used(p) > max_age_days * 86400.0:
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def configure() -> Path:
    """Choose this digest's folder, make it numba's cache folder, mark it used and prune
    old ones; returns the folder. Called once, when ``leakdem`` is imported."""
    parent = cache_parent()
    folder = parent / f"{PREFIX}{DIGEST}"
    if not _usable(folder):
        parent = Path(tempfile.gettempdir()) / f"leakdem-numba-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
        folder = parent / f"{PREFIX}{DIGEST}"
        _usable(folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba_config = sys.modules.get("numba.core.config")
    if numba_config is not None:  # numba already imported: its config read the environment then
        numba_config.CACHE_DIR = str(folder)
    try:
        os.utime(folder)  # last use, for pruning
    except OSError:
        pass
    prune(parent, current=folder)
    return folder


DIGEST = source_digest()
FOLDER = configure()

__all__ = ["DIGEST", "FOLDER", "kernel_sources", "source_digest", "cache_parent", "prune", "configure"]
