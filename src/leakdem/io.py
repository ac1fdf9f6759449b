"""Self-describing HDF5 artefacts: atomic writes, provenance, units as attributes."""
from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import tempfile
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from ._kernel_cache import DIGEST as KERNEL_DIGEST


# What a case computes does not depend on these: reading, reporting and the command line.
NOT_RUN_CODE = ("report", "studies", "cli", "export", "verify", "docs.py", "bench.py", "helpformat.py", "__main__.py")


def run_sources(root: Path | None = None) -> list[Path]:
    """Every source file a simulation's trajectory can depend on: the package but for
    ``NOT_RUN_CODE``."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    return sorted(p for p in root.rglob("*.py")
                  if "__pycache__" not in p.parts and p.relative_to(root).parts[0] not in NOT_RUN_CODE)


_RUN_DIGEST = {}


def run_digest(root: Path | None = None) -> str:
    """sha256 (16 hex) over the relative path and bytes of every ``run_sources`` file.

    A checkpoint resumes only under the same run digest: a commit that touches the docs,
    the reports or the CLI leaves a long run's checkpoints valid, an edit of the physics
    does not (the git revision alone would invalidate them at every commit)."""
    from ._kernel_cache import files_digest
    key = str(root)
    if key not in _RUN_DIGEST:
        base = Path(__file__).resolve().parent if root is None else Path(root)
        _RUN_DIGEST[key] = files_digest(run_sources(base), base)
    return _RUN_DIGEST[key]


_REVISION = []


def git_revision() -> str:
    """The source tree's git revision when this process first asked (at import), or
    ``unknown`` outside a checkout: an artefact written after a commit made during its
    run names the revision whose code ran, not the new one."""
    if not _REVISION:
        here = Path(__file__).resolve().parent
        try:
            out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                                 text=True, timeout=5)
            _REVISION.append(out.stdout.strip() or "unknown")
        except (OSError, subprocess.SubprocessError):
            _REVISION.append("unknown")
    return _REVISION[0]


def host_cpu() -> dict:
    """The processor the kernels were compiled for (numba compiles for the host's
    instruction set; whether another one gives the same bits is not checked), so two
    artefacts that differ can be told apart by their host. ``llvm_cpu``: LLVM's name of
    the target; ``cpu``: the OS's name of the processor."""
    try:
        import llvmlite.binding as llvm
        from numba.core import config as numba_config
        # NUMBA_CPU_NAME (e.g. "generic" for a cache shared by several machines) overrides the host.
        target = numba_config.CPU_NAME or llvm.get_host_cpu_name()
    except Exception:  # noqa: BLE001 - a missing name is recorded, not fatal
        target = "unknown"
    model = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "llvm_cpu": target}


def run_output_fields() -> dict:
    """``{"date", "revision", "machine"}`` of a run output written now: the columns a CSV
    run output carries and the lines a Markdown one opens with (``run_output_header``)."""
    import datetime
    return {"date": datetime.date.today().isoformat(), "revision": git_revision()[:7],
            "machine": f"{os.cpu_count()} cores, {host_cpu()['cpu']}"}


# The PNG text keys a figure's provenance is written under (tEXt chunks; matplotlib's
# ``savefig(metadata=...)`` writes them and Pillow reads them back).
PNG_KEYS = {"date": "leakdem date", "revision": "leakdem revision", "machine": "leakdem machine",
            "command": "leakdem command"}


def save_figure(fig, path, dpi: int, command: str | None = None) -> None:
    """``fig.savefig`` for a run output: a PNG carries the date, revision and machine of the
    run that drew it (and ``command``, where given) in its own file, as a Markdown or CSV
    run output does in its text; other formats are written as matplotlib writes them."""
    path = Path(path)
    meta = None
    if path.suffix.lower() == ".png":
        fields = {**run_output_fields(), **({"command": command} if command else {})}
        meta = {"Software": f"leakdem {__version__}", **{PNG_KEYS[k]: v for k, v in fields.items()}}
    fig.savefig(path, dpi=dpi, metadata=meta)


def run_output_header(command: str, computed_at=()) -> list[str]:
    """The lines every Markdown run output opens with: its date, the revision that wrote it
    (and those its artefacts were computed at), the machine and the command, as the
    manual's ``runoutput`` directive reads them."""
    fields = run_output_fields()
    made = sorted({str(r)[:7] for r in computed_at if r})
    return [f"- date: {fields['date']}",
            f"- revision: {fields['revision']}" + (f" (this output); artefacts computed at {', '.join(made)}" if made else ""),
            f"- machine: {fields['machine']}", f"- command: `{command}`", ""]


def provenance(config: dict, seed: int | None = None) -> dict:
    """Attributes every artefact carries: resolved config, seed, versions, revision, threads."""
    import numba
    import scipy

    return {
        "leakdem_version": __version__,
        "git_revision": git_revision(),
        # The compiled kernels' sources (leakdem._kernel_cache): uncommitted edits show here.
        "kernel_digest": KERNEL_DIGEST,
        "run_digest": run_digest(),
        "config_json": json.dumps(config, sort_keys=True, default=_jsonable),
        "seed": -1 if seed is None else int(seed),
        "numba_threads": int(numba.get_num_threads()),
        "versions": json.dumps({"python": platform.python_version(), "numpy": np.__version__,
                                "numba": numba.__version__, "scipy": scipy.__version__,
                                "h5py": h5py.__version__, **_HOST}),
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


class WriteError(OSError):
    """A file could not be written (disk full, quota, a folder that cannot be written):
    names the path; nothing partial is left there and the file that was there, if any,
    is kept. The command line exits with status 4."""

    def __init__(self, path, cause: BaseException | None = None, detail: str = ""):
        self.path = str(path)
        self.cause = cause
        why = (getattr(cause, "strerror", None) or str(cause)) if cause is not None else "unknown error"
        self.detail = detail
        msg = f"{self.path} could not be written ({why})"
        if detail:
            msg += f"; {detail}"
        errno_ = getattr(cause, "errno", None)
        super().__init__(errno_, msg)

    def __str__(self):
        return self.args[1] if len(self.args) > 1 else super().__str__()


def _fsync_dir(folder) -> None:
    """Make a rename in ``folder`` durable (where the platform allows opening folders)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_h5(path):
    """Open ``path`` for writing through a temporary file renamed into place on success.

    The temporary file lies in the same folder (so the rename is atomic), is flushed to
    disk (fsync) before it is renamed, and the folder after it; a failing writer, a full
    disk or an interrupted process leave any existing file untouched and no partial file
    behind. A failure to write (``OSError``: no space, quota, permissions) is raised as a
    ``WriteError`` naming ``path``.
    """
    path = Path(path)
    existed = path.exists()
    kept = "the previous file there is kept" if existed else "no partial file is left"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise WriteError(path, exc, kept) from exc
    try:
        try:
            with h5py.File(tmp, "w") as f:
                yield f
            # mkstemp creates 0600; an artefact gets the mode any new file would (umask
            # honoured), so a group on a shared cluster can read it.
            os.chmod(tmp, 0o666 & ~_umask())
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, path)
        except OSError as exc:
            if isinstance(exc, WriteError):
                raise
            raise WriteError(path, exc, kept) from exc
        _fsync_dir(path.parent)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def write_probe(folder) -> OSError | None:
    """Create and remove a file in the existing ``folder``; the error if that fails, else
    None. (A permission test would pass for root, who may still be stopped by a read-only
    filesystem or a full one.)"""
    try:
        fd, probe = tempfile.mkstemp(prefix=".leakdem-write-probe-", dir=folder)
        os.close(fd)
        os.remove(probe)
    except OSError as exc:
        return exc
    return None


def write_dataset(group, name, data, units: str, description: str = ""):
    ds = group.create_dataset(name, data=np.asarray(data), compression="gzip", compression_opts=4,
                              shuffle=True) if np.asarray(data).size > 1000 else group.create_dataset(name, data=np.asarray(data))
    ds.attrs["units"] = units
    if description:
        ds.attrs["description"] = description
    return ds


# Fixed when the package is imported, before any work: what an artefact records is the
# code and host that computed it, however long the run.
_HOST = host_cpu()
git_revision()
run_digest()


# The provenance a run output carries about itself: a ``machine:`` (``date:``, ``revision:``,
# ``command:``) line in a Markdown file's first 40 lines, a column of one value in a CSV
# file, a key of a JSON object.
CARRIED_KEYS = ("machine", "date", "revision", "command")
_CARRIED_LINE = re.compile(r"^[\s>*_\-]*(machine|run date|date|revision|git revision|command)[*_]*\s*:\s*(.+?)\s*$",
                           re.IGNORECASE)
# The one-line form of older records: "Measured <date> at revision <rev> on <machine>."
_MEASURED_LINE = re.compile(r"^Measured (\d{4}-\d\d-\d\d) at revision (\w+) on (.+?)\.?\s*$")


def carried_provenance(path) -> dict:
    """What a run output says about its own run: ``{machine, date, revision, command}``,
    those it names (the manual's ``runoutput`` directive shows them)."""
    import csv
    path = Path(path)
    out = {}
    suffix = path.suffix.lower()
    try:
        if suffix == ".json":
            text = path.read_text()
            try:
                data = json.loads(text)
            except json.JSONDecodeError:
                data = None
            if isinstance(data, dict):
                for key in CARRIED_KEYS + ("git_revision", "host", "cpu"):
                    if isinstance(data.get(key), (str, int, float)):
                        out.setdefault("revision" if key == "git_revision" else key, str(data[key]))
        elif suffix == ".csv":
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            for key in CARRIED_KEYS:
                values = {r.get(key, "") for r in rows}
                if rows and len(values) == 1 and "" not in values and None not in values:
                    out[key] = values.pop()
        elif suffix == ".png":
            from PIL import Image  # matplotlib's own dependency
            with Image.open(path) as image:
                text = dict(getattr(image, "text", {}) or {})
            for key, png_key in PNG_KEYS.items():
                if text.get(png_key):
                    out[key] = str(text[png_key])
        elif suffix in (".md", ".txt"):
            for line in path.read_text(errors="replace").splitlines()[:40]:
                m = _CARRIED_LINE.match(line)
                if m:
                    key = m.group(1).lower().replace("run date", "date").replace("git revision", "revision")
                    out.setdefault(key, m.group(2).strip("` "))
                elif (m := _MEASURED_LINE.match(line)):
                    for key, value in zip(("date", "revision", "machine"), m.groups()):
                        out.setdefault(key, value)
    except (OSError, ValueError, UnicodeDecodeError):
        pass
    return out
