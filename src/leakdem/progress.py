"""Progress bars for long runs (bed generation, shear tests, leakage cases).

Bars are off by default, so library use and tests print nothing; the command line turns
them on unless ``--quiet`` is given. They write to stderr at most every few seconds, so a
workflow log holds a readable trace rather than thousands of updates.
"""
from __future__ import annotations

from tqdm import tqdm

_enabled = False


def enable(on: bool = True) -> None:
    """Show progress bars from now on (``False``: hide them)."""
    global _enabled
    _enabled = bool(on)


def enabled() -> bool:
    return _enabled


def bar(total=None, desc: str = "", unit: str = "step") -> tqdm:
    """A bar (a silent one when bars are off); use as a context manager."""
    return tqdm(total=total, desc=desc, unit=unit, disable=not _enabled, mininterval=5.0,
                dynamic_ncols=False, ncols=100, smoothing=0.1)
