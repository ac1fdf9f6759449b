"""Our own uncertainty: the bands every quantitative claim is judged in.

A value carries two parts, combined in quadrature:

* the **replicates' spread**: the range (max - min) over the mean of the baseline's
  replicates whose opening flowed (case 2 of Table 3 on independent bed seeds; at least
  ``MIN_REPLICATES``: for three draws the range is about 1.7 standard deviations, so
  +-range covers about 90 % of a normal spread). The other cases have one realisation
  each; they are given the baseline's relative spread, which the table says;
* the **discretisation error** where it is measured: a relative error per quantity from
  the particle-size ladder (``--discretisation FILE``, columns ``quantity,rel_error,source``;
  quantities named like the series: max_settlement, pit_width, removed_mass, peak_szz,
  shoulder_szz, R_H, R_V, delta_HV, horizon). Without that table it is unmeasured, and the
  table says so.

A relative change between two cases, r = a / b - 1, has two independent realisations in
it, so its replicate part is sqrt(2) times the relative spread; the discretisation error,
a bias both cases share at one particle size, enters once (an upper bound: a bias common to
both cancels in the ratio). A claim reproduces when the paper's value lies within our value
+- its uncertainty and the trend's sign holds; a change whose band holds zero has no sign,
and its claim is not measurable.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import ConfigError

__all__ = ["QUANTITIES", "CHANGE_PREFIX", "case_label", "Discretisation", "Band", "single", "change"]

# A row "change:<quantity>:<case a>/<case b>" (cases as W<m>_gwl<m>) is the discretisation
# error of that change between two cases, its ratio carried down the change ladder
# (leakdem.studies.change_ladder); "change:<quantity>" is one for every pair. Without one a
# change's error is unmeasured, never the quantity's own absolute error.
CHANGE_PREFIX = "change:"
QUANTITIES = ("max_settlement", "pit_width", "removed_mass", "peak_szz", "peak_surge", "shoulder_szz", "R_H", "R_V",
              "delta_HV", "horizon")


def case_label(W: float, gwl: float) -> str:
    """A case in a change row's pair: its opening (paper m) and water table (m), as in its
    artefact's key (W0.17_gwl4)."""
    return f"W{W:g}_gwl{gwl:g}"


@dataclass
class Discretisation:
    """Relative discretisation errors per quantity (empty: unmeasured)."""

    rel: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)
    path: Path | None = None
    paths: tuple = ()

    @classmethod
    def from_csvs(cls, paths) -> "Discretisation":
        """Several tables in one (a later table's row replaces an earlier one's)."""
        rel, src = {}, {}
        paths = [Path(p) for p in paths]
        for p in paths:
            d = cls.from_csv(p)
            rel.update(d.rel)
            src.update(d.source)
        return cls(rel, src, paths[0] if paths else None, tuple(paths))

    def shown(self, names: bool = False) -> str:
        """The tables read, by path (``names``: by file name)."""
        paths = self.paths or ((self.path,) if self.path else ())
        return ", ".join(p.name if names else str(p) for p in map(Path, paths))

    def change(self, quantity: str, a: str | None = None, b: str | None = None) -> float | None:
        """The discretisation error of the change a / b of ``quantity``: its pair's row, else
        a row for every pair, else None (unmeasured)."""
        if a is not None and b is not None:
            e = self.rel.get(f"{CHANGE_PREFIX}{quantity}:{a}/{b}")
            if e is not None:
                return e
        return self.rel.get(f"{CHANGE_PREFIX}{quantity}")

    @classmethod
    def from_csv(cls, path) -> "Discretisation":
        path = Path(path)
        if not path.exists():
            raise ConfigError("--discretisation", str(path), "an existing CSV file (quantity,rel_error,source)")
        rel, src = {}, {}
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        for k, row in enumerate(rows):
            q = (row.get("quantity") or "").strip()
            name, pair = q, ""
            if q.startswith(CHANGE_PREFIX):
                name, _, pair = q.removeprefix(CHANGE_PREFIX).partition(":")
            if name not in QUANTITIES or (pair and pair.count("/") != 1):
                raise ConfigError(f"--discretisation row {k + 2}: quantity", q,
                                  f"one of {', '.join(QUANTITIES)}, or {CHANGE_PREFIX}<one of them>[:<case a>/<case b>] "
                                  "for the discretisation error of a change between two cases")
            try:
                e = float(row.get("rel_error", ""))
            except ValueError:
                raise ConfigError(f"--discretisation row {k + 2}: rel_error", row.get("rel_error"),
                                  "a relative error >= 0 (0.05 for 5 %)") from None
            if not (math.isfinite(e) and e >= 0):
                raise ConfigError(f"--discretisation row {k + 2}: rel_error", e, "a relative error >= 0")
            rel[q], src[q] = e, (row.get("source") or "").strip()
        return cls(rel, src, path)

    def get(self, quantity: str) -> float | None:
        return self.rel.get(quantity)

    def note(self, quantity: str) -> str:
        e = self.rel.get(quantity)
        if e is None:
            return "discretisation error unmeasured" + ("" if self.path is None else
                                                        f" ({quantity} not in {self.shown(names=True)})")
        return f"discretisation {100 * e:.1f} %" + (f" ({self.source[quantity]})" if self.source.get(quantity) else "")


@dataclass
class Band:
    """``value`` +- ``u`` (absolute; NaN when the replicates' spread is unmeasured)."""

    value: float
    u: float
    note: str

    @property
    def measured(self) -> bool:
        return math.isfinite(self.u)

    def contains(self, x: float) -> bool:
        return self.measured and abs(x - self.value) <= self.u

    def signed(self) -> bool:
        """The band excludes zero: the value's sign is established."""
        return self.measured and abs(self.value) > self.u

    def text(self, scale: float = 1.0, unit: str = "", digits: int = 1, sign: bool = False) -> str:
        fmt = f"{{:{'+' if sign else ''}.{digits}f}}"
        v = fmt.format(self.value * scale)
        u = f"{self.u * scale:.{digits}f}" if self.measured else "?"
        return f"{v} +- {u}{(' ' + unit) if unit else ''} ({self.note})"


def _combine(rel_rep, rel_disc, factor=1.0):
    if rel_rep is None:
        return math.nan
    return math.sqrt((factor * rel_rep) ** 2 + (rel_disc or 0.0) ** 2)


def _note(rel_rep, rep_note, disc, quantity, own: bool):
    if rel_rep is None:
        rep = rep_note
    else:
        rep = f"baseline replicates' range {100 * rel_rep:.1f} %" + ("" if own else " (the baseline's, for this case)")
    return f"{rep}; {disc.note(quantity)}"


def single(value: float, rel_rep: float | None, rep_note: str, disc: Discretisation, quantity: str,
           own: bool = False) -> Band:
    """One case's value; ``rel_rep`` its relative replicate spread (the baseline's: ``own``
    says whether this value is the baseline's own)."""
    rel = _combine(rel_rep, disc.get(quantity))
    return Band(value, abs(value) * rel, _note(rel_rep, rep_note, disc, quantity, own))


def change(r: float, rel_rep: float | None, rep_note: str, disc: Discretisation, quantity: str) -> Band:
    """A relative change between two cases, ``r = a / b - 1``: replicate part sqrt(2) x the
    relative spread (two realisations), discretisation once."""
    rel = _combine(rel_rep, disc.get(quantity), math.sqrt(2.0))
    return Band(r, abs(1.0 + r) * rel, "two cases: sqrt(2) x " + _note(rel_rep, rep_note, disc, quantity, True))
