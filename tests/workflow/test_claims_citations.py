"""Every claim cites the paper's section where its sentence stands: the section numbers and
titles are parsed from the paper's text, and each quoted passage is found in the cited
section. "Sec." references in the claims' code name sections the paper has."""
from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

from leakdem.report import claims as claims_pkg
from leakdem.report import horizon as horizon_mod
from leakdem.report.claims import CITATIONS, CLAIMS, QUOTES, SECTIONS

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO.parent / "shared" / "paper" / "wang2025_water_17_3400.txt"
HEADING = re.compile(r"^(\d+(?:\.\d+)*)\.\s+(\S.*?)\s*$")
BACK_MATTER = ("Author Contributions", "Funding", "References")


@pytest.fixture(scope="module")
def paper():
    if not PAPER.exists():
        pytest.skip(f"the paper's text is not beside this checkout ({PAPER})")
    sections, body, current = {}, {}, None
    for line in PAPER.read_text(encoding="utf-8").splitlines():
        m = HEADING.match(line)
        if m and len(m.group(2)) < 80:
            current = m.group(1)
            sections[current] = m.group(2)
            body[current] = []
        elif line.strip() in BACK_MATTER:
            current = None
        elif current is not None:
            body[current].append(line)
    return sections, {k: _words(" ".join(v)) for k, v in body.items()}


def _words(text: str) -> str:
    """Words only: case, punctuation, dashes, superscripts lost in the text file (10^6 is
    "106" there) and Unicode forms do not decide a match."""
    text = unicodedata.normalize("NFKC", text).replace("^", "").replace("’", "'")
    return " ".join(re.findall(r"[^\W_]+", text.lower()))


def test_the_paper_has_its_sections(paper):
    sections, _ = paper
    assert sections["3.4"] == "Limitations and Future Prospects" and sections["4"] == "Conclusions"
    assert sections["3.3.2"] == "Effect of Groundwater Level"


def test_every_cited_section_exists_with_its_title(paper):
    sections, _ = paper
    for number, title in SECTIONS.items():
        assert sections.get(number) == title, number


@pytest.mark.parametrize("cid", [c.id for _, c in CLAIMS])
def test_every_quoted_passage_stands_in_its_section(paper, cid):
    _, body = paper
    text, sec, _ = CITATIONS[cid]
    assert sec in body, (cid, sec)
    for passage in (p.strip() for p in text.split("...")):
        assert _words(passage) in body[sec], (cid, sec, passage)
    assert f"(Sec. {sec} {SECTIONS[sec]};" in QUOTES[cid]


def test_no_claim_cites_the_limitations_or_the_conclusions_for_a_number(paper):
    assert not {sec for _, sec, _ in CITATIONS.values()} & {"3.4", "4"}


def test_sec_references_in_the_claims_code_name_sections_the_paper_has(paper):
    sections, _ = paper
    files = list(Path(claims_pkg.__file__).parent.glob("*.py")) + [Path(horizon_mod.__file__)]
    refs = set()
    for f in files:
        for m in re.finditer(r"(?<!SPEC, )Secs?\. (\d+(?:\.\d+)*)", f.read_text()):
            refs.add((f.name, m.group(1).rstrip(".")))
    criteria = " ".join(c.criterion for _, c in CLAIMS)
    refs |= {("criteria", m.group(1)) for m in re.finditer(r"Sec\. (\d+(?:\.\d+)*)", criteria)}
    assert refs, "no references found"
    assert {r for r in refs if r[1] not in sections} == set()
