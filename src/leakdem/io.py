"""Self-describing HDF5 artefacts: atomic writes, provenance, units as attributes."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import tempfile
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from ._kernel_cache import DIGEST as KERNEL_DIGEST


def git_revision() -> str:
    """The source tree's git revision, or ``unknown`` outside a checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(config: dict, seed: int | None = None) -> dict:
    """Attributes every artefact carries: resolved config, seed, versions, revision, threads."""
    import numba
    import scipy

    return {
        "leakdem_version": __version__,
        "git_revision": git_revision(),
        # The compiled kernels' sources (leakdem._kernel_cache): uncommitted edits show here.
        "kernel_digest": KERNEL_DIGEST,
        "config_json": json.dumps(config, sort_keys=True, default=_jsonable),
        "seed": -1 if seed is None else int(seed),
        "numba_threads": int(numba.get_num_threads()),
        "versions": json.dumps({"python": platform.python_version(), "numpy": np.__version__,
                                "numba": numba.__version__, "scipy": scipy.__version__,
                                "h5py": h5py.__version__}),
    }


def _jsonable(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if hasattr(v, "__dict__"):
        return v.__dict__
    return str(v)


def _umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_h5(path):
    """Open ``path`` for writing through a temporary file renamed into place on success.

    A failing writer leaves any existing file untouched and no partial file behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".tmp.h5", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            yield f
        # mkstemp creates 0600; an artefact gets the mode any new file would (umask honoured),
        # so a group on a shared cluster can read it.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def write_dataset(group, name, data, units: str, description: str = ""):
    ds = group.create_dataset(name, data=np.asarray(data), compression="gzip", compression_opts=4,
                              shuffle=True) if np.asarray(data).size > 1000 else group.create_dataset(name, data=np.asarray(data))
    ds.attrs["units"] = units
    if description:
        ds.attrs["description"] = description
    return ds
