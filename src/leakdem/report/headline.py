"""The README's generated blocks: what the default reproduces, read from the committed run
outputs, never typed.

A block sits between ``<!-- generated: NAME from PATH -->`` and ``<!-- generated: end -->``;
``make docs-figures`` refreshes every block after copying the run outputs, and the test
suite fails when a block no longer says what its run output holds.

    python -m leakdem.report.headline README.md            # refresh the blocks
    python -m leakdem.report.headline --check README.md    # exit 1 when one is stale
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

__all__ = ["BLOCKS", "claims_headline", "run_record", "refresh", "stale_blocks", "main"]

_BEGIN = re.compile(r"<!-- generated: (?P<name>[\w-]+) from (?P<src>\S+) -->\n")
END = "<!-- generated: end -->"


_HEADER_LINE = re.compile(r"- (date|revision|machine|command): ")


def _provenance(text: str) -> str:
    """``date, revision, machine`` from a run output's ``- date:`` lines (empty if none)."""
    keys = {}
    for line in text.splitlines():
        m = re.match(r"- (date|revision|machine): (.*)", line)
        if m:
            keys[m.group(1)] = m.group(2).strip()
    return ", ".join(f"{k} {keys[k]}" for k in ("date", "revision", "machine") if k in keys)


def claims_headline(src: Path) -> str:
    """The summary headline of a claims.md, with the run's provenance."""
    text = Path(src).read_text()
    part = text.split("## Summary", 1)
    if len(part) < 2:
        raise ValueError(f"{src} has no '## Summary' section")
    head = next((ln for ln in part[1].splitlines() if ln.startswith("**")), None)
    if head is None:
        raise ValueError(f"{src}: no headline line in its summary")
    when = part[1].splitlines()[0].strip(" ()")
    prov = _provenance(text)
    return f"{head}\n\nRead {when}; from `{src}`" + (f" ({prov})" if prov else "") + "."


def run_record(src: Path) -> str:
    """The default run's wall time and machine, from its record's first bullet lines."""
    text = Path(src).read_text()
    lines = text.splitlines()
    measured = [ln for ln in lines if ln.startswith("Measured ")][:1]
    bullets = [ln for ln in lines if ln.startswith("- ") and not _HEADER_LINE.match(ln)][:3]
    if not bullets:
        raise ValueError(f"{src} has no record lines")
    prov = _provenance(text)
    tail = f"\n\n(from `{src}`" + (f": {prov}" if prov else "") + ")"
    return "\n".join(measured + [""] + bullets if measured else bullets) + tail


BLOCKS = {"claims-headline": claims_headline, "run-record": run_record}


def _blocks(text: str):
    for m in _BEGIN.finditer(text):
        end = text.find(END, m.end())
        if end < 0:
            raise ValueError(f"generated block {m.group('name')} has no end marker")
        yield m, end


def _root(readme: Path) -> Path:
    """The repository root the blocks' sources are named from: the README's folder, or
    the one above a manual page that holds ``docs/``."""
    for folder in (readme.parent, *readme.parents):
        if (folder / "docs" / "runs").is_dir():
            return folder
    return readme.parent


def refresh(readme: Path, root: Path | None = None) -> str:
    """The README (or a manual page) with every generated block rewritten from its source."""
    readme = Path(readme)
    root = _root(readme) if root is None else Path(root)
    text = readme.read_text()
    out, pos = [], 0
    for m, end in _blocks(text):
        name, src = m.group("name"), m.group("src")
        if name not in BLOCKS:
            raise ValueError(f"unknown generated block {name!r}; known: {sorted(BLOCKS)}")
        out += [text[pos:m.end()], BLOCKS[name](root / src).replace(str(root / src), src), "\n"]
        pos = end
    out.append(text[pos:])
    return "".join(out)


def stale_blocks(readme: Path, root: Path | None = None) -> list[str]:
    """The names of the blocks whose text differs from what their source says now."""
    text = Path(readme).read_text()
    new = refresh(readme, root)
    if new == text:
        return []
    fresh = {m.group("name"): new[m.end():e] for m, e in _blocks(new)}
    return [m.group("name") for m, e in _blocks(text) if text[m.end():e] != fresh.get(m.group("name"))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("readme", type=Path, nargs="+", help="README.md and the manual pages with generated blocks")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 when a block is stale")
    args = ap.parse_args(argv)
    stale_any = False
    for path in args.readme:
        if args.check:
            for name in stale_blocks(path):
                stale_any = True
                print(f"{path}: generated block {name} is stale (run make docs-figures)", file=sys.stderr)
        else:
            path.write_text(refresh(path))
    return 1 if stale_any else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
