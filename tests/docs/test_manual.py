"""The manual (docs/manual, Sphinx + MyST) builds with warnings as errors, every built page
parses and every internal link, anchor and image in it resolves; its run outputs appear
with their provenance, or say that they are missing and how to make them.

``make docs`` runs the same build into docs/_build/html; here it goes into a temporary
folder, so the test suite (and CI, which runs ``make test``) builds the manual on every
run without writing into the tree.
"""
from __future__ import annotations

import csv
import re
import subprocess
import sys
import textwrap
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

REPO = Path(__file__).resolve().parents[2]
MANUAL = REPO / "docs" / "manual"
RUNS = REPO / "docs" / "runs"
sys.path.insert(0, str(MANUAL / "_ext"))
import runoutput  # noqa: E402

# The run outputs the manual names by file, committed or still to come: every one of the
# studies' registry (leakdem.studies.STUDIES).
from leakdem.studies import run_outputs  # noqa: E402
EXPECTED_RUN_OUTPUTS = sorted({o.name for _, o in run_outputs()})


def _sources():
    return [p for p in sorted(MANUAL.rglob("*.md")) if "_build" not in p.parts]


def _runoutput_blocks():
    """``(page, name, options)`` for every ``{runoutput}`` block of the manual's sources."""
    out = []
    for page in _sources():
        text = re.sub(r"^````.*?^````", "", page.read_text(), flags=re.S | re.M)  # examples of the syntax
        for m in re.finditer(r"```\{runoutput\}\s+(\S+)\n(.*?)```", text, flags=re.S):
            opts = dict(re.findall(r"^:([\w-]+):\s*(.*)$", m.group(2), flags=re.M))
            out.append((page, m.group(1), opts))
    return out


def _sphinx(src: Path, out: Path, timeout=600):
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
                           "-d", str(out / "doctrees"), str(src), str(out / "html")],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("manual")
    proc = _sphinx(MANUAL, out)
    assert proc.returncode == 0, f"the manual does not build with -W:\n{proc.stdout[-3000:]}\n{proc.stderr[-6000:]}"
    return out / "html"


class _Page(HTMLParser):
    """The links, images, scripts, style sheets and ids of one HTML page."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.refs, self.ids, self.tags, self.text = [], set(), [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        for key in ("id", "name"):
            if a.get(key) and (key == "id" or tag == "a"):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key) and not (tag == "link" and a.get("rel") in ("preconnect", "dns-prefetch")):
                self.refs.append((tag, key, a[key]))

    def handle_data(self, data):
        self.text.append(data)


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def test_manual_builds_without_warnings(built):
    assert (built / "index.html").is_file()
    for src in _sources():
        rel = src.relative_to(MANUAL).with_suffix(".html")
        assert (built / rel).is_file(), f"{src} was not built"


def test_every_page_parses_and_every_internal_link_and_image_resolves(built):
    pages = {p: _parse(p) for p in sorted(built.rglob("*.html"))}
    assert len(pages) >= len(_sources())
    broken = []
    for path, page in pages.items():
        assert "html" in page.tags and "body" in page.tags and "title" in page.tags, f"{path}: not a whole page"
        for tag, key, ref in page.refs:
            parts = urlsplit(ref)
            if parts.scheme in ("http", "https", "mailto", "data", "javascript") or ref.startswith("//"):
                continue
            target = path if not parts.path else (path.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                broken.append(f"{path.relative_to(built)}: <{tag} {key}={ref!r}> -> no such file")
                continue
            if parts.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else _parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{path.relative_to(built)}: <{tag} {key}={ref!r}> -> no such anchor")
    assert not broken, "\n".join(broken[:50])


def test_every_named_run_output_is_wired_in():
    names = {name for _, name, _ in _runoutput_blocks()}
    text = "\n".join(p.read_text() for p in _sources())
    # Every run output of the registry is shown on one of its study's pages (a runoutput
    # block or a download link).
    for s, o in run_outputs():
        shown = [pg for pg in s.pages if (o.name in {n for page, n, _ in _runoutput_blocks()
                                                      if page.relative_to(MANUAL).with_suffix("").as_posix() == pg})
                 or f"../runs/{o.name}" in (MANUAL / f"{pg}.md").read_text()
                 or f"runs/{o.name}" in (MANUAL / f"{pg}.md").read_text()]
        assert shown, f"{o.name} (study {s.name}) is on none of its pages {s.pages}"
    # Every committed run output is a registry entry and shown by a page.
    registered = set(EXPECTED_RUN_OUTPUTS)
    unregistered = [p.name for p in sorted(RUNS.iterdir()) if p.is_file() and p.name not in registered]
    assert not unregistered, f"docs/runs/ files no study of leakdem.studies names: {unregistered}"
    orphans = [p.name for p in sorted(RUNS.iterdir()) if p.is_file() and p.name not in names
               and f"../runs/{p.name}" not in text]
    assert not orphans, f"docs/runs/ files no page shows: {orphans}"
    # A missing run output must say how to make it.
    for page, name, opts in _runoutput_blocks():
        assert opts.get("command") or opts.get("made-by"), f"{page.name}: {name} names no command"


def test_run_outputs_show_provenance_or_say_they_are_missing(built):
    for page, name, opts in _runoutput_blocks():
        html = (built / page.relative_to(MANUAL).with_suffix(".html")).read_text()
        text = " ".join(re.sub(r"<[^>]+>", " ", html).split())
        if (RUNS / name).is_file():
            assert f"Run output docs/runs/{name}" in text, (page.name, name)
            assert re.search(rf"docs/runs/{re.escape(name)} , (committed \d{{4}}-\d\d-\d\d at revision \w+|not committed yet)",
                             text), (page.name, name)
        else:
            assert f"{runoutput.MISSING}: docs/runs/{name}" in text, (page.name, name)
            assert (opts.get("command") or opts.get("made-by")) in text, (page.name, name)


def test_speed_page_states_both_lammps_styles_beside_leakdem(built):
    text = " ".join(re.sub(r"<[^>]+>", " ", (built / "speed.html").read_text()).split())
    assert "pair granular" in text and "gran/hooke/history" in text
    with open(RUNS / "lammps_same_bed.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["code"] for r in rows} == {"leakdem", "LAMMPS"}
    assert all(r["date"] and r["machine"] and r["command"] for r in rows)
    title, cells = runoutput.ratio_column(rows, "code=leakdem,cores,mparticle_steps_per_s")
    assert title in text
    for row, cell in zip(rows, cells):
        assert (cell == "") == (row["code"] == "leakdem")
        assert not cell or cell in text


def test_ratio_column_divides_like_for_like():
    rows = [{"code": "a", "cores": "1", "v": "10"}, {"code": "a", "cores": "2", "v": "15-20"},
            {"code": "b", "cores": "1", "v": "5"}, {"code": "b", "cores": "2", "v": "10"}]
    assert runoutput.ratio_column(rows, "code=a,cores,v") == ("a / this", ["", "", "2.0x", "1.5-2.0x"])


def test_git_provenance_skips_a_pure_rename():
    """The date of a run output moved into docs/runs/ is that of its last change, not of
    the move."""
    info = runoutput.git_provenance(RUNS / "claims_default.md", REPO)
    if not info.get("revision"):
        pytest.skip("not a git checkout with history")
    moved = subprocess.run(["git", "-C", str(REPO), "log", "-1", "--format=%h", "--", "docs/runs/claims_default.md"],
                           capture_output=True, text=True).stdout.strip()
    log = subprocess.run(["git", "-C", str(REPO), "log", "--follow", "--format=%h", "--", "docs/runs/claims_default.md"],
                         capture_output=True, text=True).stdout.split()
    assert info["revision"] in log
    if len(log) > 1 and moved == log[0]:
        status = subprocess.run(["git", "-C", str(REPO), "show", "--format=", "--name-status", "-M", moved],
                                capture_output=True, text=True).stdout
        if re.search(r"^R100\s+\S+\s+docs/runs/claims_default.md$", status, flags=re.M):
            assert info["revision"] != moved


def test_a_small_manual_renders_present_and_missing_run_outputs(tmp_path):
    """The directive on its own, in a project of one page outside any git checkout: a
    Markdown, CSV and JSON run output with the machine they carry, an image, and a missing
    one that renders the admonition, all without a warning."""
    src, runs = tmp_path / "src", tmp_path / "runs"
    src.mkdir()
    runs.mkdir()
    (runs / "study.md").write_text("# Study\n\nmachine: test box, 2 cores\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    (runs / "speeds.csv").write_text("date,machine,code,cores,v\n2026-01-01,box,a,1,10\n2026-01-01,box,b,1,5\n")
    (runs / "bench.json").write_text('{"machine": "box", "records": [{"name": "dem_static", "threads": 1, '
                                     '"particle_steps_per_s": 1000000}]}\n')
    import shutil
    shutil.copy(REPO / "docs" / "runs" / "figV2_shoulder_defect.png", runs / "fig.png")
    (src / "conf.py").write_text(textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(MANUAL / '_ext')!r})
        extensions = ["myst_parser", "runoutput"]
        runoutput_dir = {str(runs)!r}
        runoutput_repo = {str(tmp_path)!r}
        html_theme = "alabaster"
    """))
    (src / "index.md").write_text(textwrap.dedent("""
        # Test

        ```{runoutput} study.md
        :command: make study
        ```

        ```{runoutput} speeds.csv
        :ratio-against: code=a,cores,v
        ```

        ```{runoutput} bench.json
        :command: make bench
        ```

        ```{runoutput} fig.png
        :alt: a figure
        :caption: A figure.
        :command: make fig
        ```

        ```{runoutput} not_yet.md
        :command: snakemake -j2 not_yet
        ```
    """))
    proc = _sphinx(src, tmp_path / "out", timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    html = (tmp_path / "out" / "html" / "index.html").read_text()
    text = " ".join(re.sub(r"<[^>]+>", " ", html).split())
    assert f"{runoutput.MISSING}: runs/not_yet.md" in text and "snakemake -j2 not_yet" in text
    assert "Run output missing" in text
    assert "not committed yet" in text and "machine test box, 2 cores" in text and "machine box" in text
    assert "2.0x" in text and "a / this" in text
    assert "dem_static" in text and "1000000" in text
    assert re.search(r'<img[^>]+alt="a figure"', html) and (tmp_path / "out" / "html" / "_images" / "fig.png").is_file()
    assert "rubric" in html and "Study" in text  # a heading of a run output is a rubric, not a section
