"""The verification table: one row per checked quantity, written as CSV and Markdown."""
from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass
from pathlib import Path

COLUMNS = ("scene", "quantity", "measured", "reference", "tolerance", "unit", "passed", "source")


@dataclass(frozen=True)
class Row:
    """One check. ``measured`` is a number; ``reference`` a number or a stated range/trend;
    ``tolerance`` says what counts as agreement and where the band comes from lives in
    ``source`` with the reference's origin. ``passed`` is the verdict, never edited after."""

    scene: str
    quantity: str
    measured: float
    reference: str
    tolerance: str
    unit: str
    passed: bool
    source: str

    def __post_init__(self):
        for key in ("reference", "tolerance", "source"):
            if not str(getattr(self, key)).strip():
                raise ValueError(f"verify row {self.scene}/{self.quantity}: {key} is empty")


def within(measured: float, reference: float, rel: float) -> bool:
    return math.isfinite(measured) and abs(measured - reference) <= rel * abs(reference)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_table(rows, out_dir: Path, header: str = "") -> tuple[Path, Path]:
    """Write ``verify.csv`` and ``verify.md`` in ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "verify.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            d = asdict(r)
            d["measured"] = repr(float(d["measured"]))
            d["passed"] = "pass" if r.passed else "FAIL"
            w.writerow(d)
    md_path = out_dir / "verify.md"
    lines = [header.rstrip(), ""] if header else []
    lines += ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        cells = [r.scene, r.quantity, _fmt(float(r.measured)), r.reference, r.tolerance, r.unit,
                 "pass" if r.passed else "**FAIL**", r.source]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path
