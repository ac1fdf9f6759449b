"""The README quotes measured numbers only through its generated blocks, and each block
says what its committed run output holds: a deliberately wrong number fails."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

from leakdem.report.headline import END, refresh, stale_blocks

REPO = Path(__file__).resolve().parents[2]


def test_readme_and_front_page_blocks_are_current():
    for page in (REPO / "README.md", REPO / "docs/manual/index.md"):
        assert stale_blocks(page) == [], f"run make docs-figures to refresh {page.name}'s blocks"


def test_a_wrong_number_in_a_block_fails(tmp_path):
    (tmp_path / "docs/runs").mkdir(parents=True)
    for name in ("claims_default.md", "default_run.md"):
        shutil.copy(REPO / "docs/runs" / name, tmp_path / "docs/runs" / name)
    readme = tmp_path / "README.md"
    readme.write_text((REPO / "README.md").read_text())
    assert stale_blocks(readme) == []
    text = readme.read_text()
    m = re.search(r"\*\*(\d+) of (\d+) predictions reproduced", text)
    wrong = text.replace(m.group(0), f"**{int(m.group(1)) + 1} of {m.group(2)} predictions reproduced", 1)
    readme.write_text(wrong)
    assert stale_blocks(readme) == ["claims-headline"]
    readme.write_text(refresh(readme))          # make docs-figures puts it right
    assert stale_blocks(readme) == []


def _outside_blocks(text: str) -> str:
    out, pos = [], 0
    for m in re.finditer(r"<!-- generated: [\w-]+ from \S+ -->\n", text):
        out.append(text[pos:m.start()])
        pos = text.index(END, m.end()) + len(END)
    out.append(text[pos:])
    body = "".join(out)
    return re.sub(r"```.*?```", "", body, flags=re.S)     # commands, not measurements


def test_no_measured_number_is_typed_outside_the_blocks():
    # A measured figure has a unit of time, memory or a relative error; the README's other
    # numbers are the study's settings (the box, the disks' scale, the cases) and versions.
    body = _outside_blocks((REPO / "README.md").read_text())
    measured = re.findall(r"\b\d+(?:\.\d+)?\s*(?:min|minutes|s\b|CPU-?h|CPU-?min|GB|MB|%)", body)
    allowed = {"90 %"}            # the intervals' level, a setting of the criteria
    assert [m for m in measured if m not in allowed] == [], "quote it through a generated block"
