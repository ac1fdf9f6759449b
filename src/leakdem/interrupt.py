"""Stopping a long run cleanly on SIGTERM or SIGINT.

A batch system ends a job that reaches its wall time with SIGTERM (and SIGKILL a grace
period later); Ctrl-C sends SIGINT. While ``handling()`` is active (the command line
turns it on for ``case``, ``bed``, ``shear`` and ``calibrate``) the first such signal only
sets a flag; the run polls it at its next safe step, between two kernel calls, and ends
there by raising ``Interrupted``: a case first writes a checkpoint of that very step, so
the same command with ``--auto-resume`` continues from it. A second signal while the run
is still finishing stops at once (no checkpoint is written then; the previous ones stay).

The exit status is the shell's for a process ended by the signal: 128 + its number, 143
for SIGTERM and 130 for SIGINT (``EXIT_STATUS``), so schedulers and shells read it as
what it was.
"""
from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGTERM, signal.SIGINT)
EXIT_STATUS = {int(s): 128 + int(s) for s in SIGNALS}  # 143 SIGTERM, 130 SIGINT

_requested: int | None = None
_active: tuple = ()  # the signals ``handling`` catches now


class Interrupted(BaseException):
    """A run ended early on a signal. A ``BaseException``, as ``KeyboardInterrupt``, so
    that no ``except Exception`` on the way swallows it. ``message`` says where the run
    stopped and how it goes on (set by the scene that stopped)."""

    def __init__(self, signum: int, message: str = "", immediate: bool = False):
        self.signum = int(signum)
        self.message = message
        self.immediate = immediate
        super().__init__(message or self.name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def status(self) -> int:
        return 128 + self.signum


def requested() -> int | None:
    """The signal number received and not yet acted on, or None."""
    return _requested


def request(signum: int = signal.SIGTERM) -> None:
    """Ask the running scene to stop at its next safe step, as a signal would."""
    global _requested
    _requested = int(signum)


def clear() -> None:
    global _requested
    _requested = None


def check(message: str = "") -> None:
    """Raise ``Interrupted`` if a stop was requested (call it between kernel calls)."""
    if _requested is not None:
        raise Interrupted(_requested, message)


def _handler(signum, frame):  # noqa: ARG001
    global _requested
    if _requested is not None:
        raise Interrupted(signum, f"a second {signal.Signals(signum).name} stopped the run at once",
                          immediate=True)
    _requested = int(signum)
    try:
        os.write(2, (f"leakdem: {signal.Signals(signum).name} received: stopping at the next safe step "
                     f"(a second signal stops at once)\n").encode())
    except OSError:
        pass


@contextmanager
def handling(signals=SIGNALS):
    """Catch ``signals`` in the block (main thread only; elsewhere a no-op); restores the
    previous handlers and clears the flag after."""
    global _active
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    clear()
    old = {s: signal.signal(s, _handler) for s in signals}
    _active = tuple(signals)
    try:
        yield
    finally:
        _active = ()
        for s, h in old.items():
            signal.signal(s, h)
        clear()


def reinstall() -> None:
    """Install the handlers of ``handling`` again. A library may replace the process's
    handlers behind Python's back (gmsh's initialisation resets SIGTERM to its default,
    which ends the process), so a scene calls this after using one (the case after
    meshing its fluid domain)."""
    if _active and threading.current_thread() is threading.main_thread():
        for s in _active:
            signal.signal(s, _handler)


__all__ = ["Interrupted", "EXIT_STATUS", "SIGNALS", "handling", "reinstall", "requested", "request", "clear",
           "check"]
