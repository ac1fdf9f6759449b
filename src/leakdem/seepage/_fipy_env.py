"""The process around FiPy: ``PATH`` for its gmsh check, and an argument list of its own.

FiPy runs ``gmsh --version`` even to read a ``.msh`` file; in a virtual environment the
``gmsh`` executable is ``sys.prefix/bin/gmsh``, so that folder goes first on ``PATH``.

FiPy also reads the process's ``sys.argv`` while its modules are imported: an option
parser looks for ``--cache`` and ``--no-cache`` in every argument that contains them,
and ``--inline``, ``--scipy``, ``--petsc``, ``--trilinos``, ``--pyamgx``, ``--lsmlib``,
``--skfmm`` switch its behaviour. An argument of leakdem's (``bench --cache-dir``) or of
pytest's (``--cache-clear``) then ends the process with optparse's ``no such option``.
Once this module is imported (``leakdem.seepage`` and ``seepage.darcy`` import it before
FiPy is ever imported), every module of ``fipy`` is executed with ``sys.argv`` set to
the program name alone (``own_argv``), wherever the import happens, and FiPy takes its
settings from its environment variables (``FIPY_SOLVERS``, ``FIPY_CACHE``) only.
"""
from __future__ import annotations

import importlib.abc
import os
import sys
from contextlib import contextmanager

_bin = os.path.join(sys.prefix, "bin")
if _bin not in os.environ.get("PATH", "").split(os.pathsep):
    os.environ["PATH"] = _bin + os.pathsep + os.environ.get("PATH", "")


@contextmanager
def own_argv():
    """``sys.argv`` is the program name alone inside the block (restored after)."""
    saved = sys.argv
    sys.argv = list(saved[:1]) or [""]
    try:
        yield
    finally:
        sys.argv = saved


class _OwnArgvLoader(importlib.abc.Loader):
    """A module loader that executes its module under ``own_argv``; everything else is
    the wrapped loader's (resources, source, code)."""

    def __init__(self, loader):
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        with own_argv():
            self._loader.exec_module(module)

    def __getattr__(self, name):
        return getattr(self._loader, name)


class _FipyArgvFinder(importlib.abc.MetaPathFinder):
    """Finds ``fipy`` and its submodules with the other finders and hands them to
    ``_OwnArgvLoader``."""

    def find_spec(self, name, path=None, target=None):
        if name != "fipy" and not name.startswith("fipy."):
            return None
        for finder in sys.meta_path:
            if finder is self or isinstance(finder, _FipyArgvFinder) or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None:
                if spec.loader is not None and not isinstance(spec.loader, _OwnArgvLoader):
                    spec.loader = _OwnArgvLoader(spec.loader)
                return spec
        return None


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _FipyArgvFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _FipyArgvFinder())


install()

__all__ = ["own_argv", "install"]
