"""Open any leakdem artefact, refusing missing, non-HDF5 and foreign files by name."""
from __future__ import annotations

from pathlib import Path

import h5py

from ..errors import ConfigError

LEAKDEM_KINDS = ("leakdem-bed", "leakdem-case", "leakdem-shear", "leakdem-shear-test",
                 "leakdem-case-checkpoint")


def open_leakdem(path, kinds=None, argument: str = "ARTEFACT") -> h5py.File:
    """Open ``path`` read-only; it must be an HDF5 file whose ``kind`` is a leakdem kind.

    ``kinds`` narrows the accepted kinds (default: any ``leakdem-*``). Every refusal
    is a ``ConfigError`` naming ``argument``, the path and what is allowed."""
    path = Path(path)
    wanted = " or ".join(kinds) if kinds else "leakdem-bed, leakdem-case or leakdem-shear"
    what = f"an existing leakdem artefact (.h5 of kind {wanted})"
    if not path.exists():
        raise ConfigError(argument, str(path), f"{what}; no such file")
    if not path.is_file():
        raise ConfigError(argument, str(path), f"{what}; this is a directory")
    if not h5py.is_hdf5(path):
        raise ConfigError(argument, str(path), f"{what}; this file is not HDF5")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ConfigError(argument, str(path), f"{what}; it cannot be read ({exc})") from None
    kind = f.attrs.get("kind")
    kind = kind.decode() if isinstance(kind, bytes) else kind
    ok = isinstance(kind, str) and (kind in kinds if kinds else kind.startswith("leakdem-"))
    if not ok:
        f.close()
        found = "no 'kind' attribute" if kind is None else f"kind {kind!r}"
        raise ConfigError(argument, str(path), f"{what}; this HDF5 file has {found}")
    return f
