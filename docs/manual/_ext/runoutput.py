"""Run outputs in the manual: the ``runoutput`` directive.

Every measured number and figure of the manual is a file a run wrote, kept under
``docs/runs/`` (``make docs-figures`` copies them there from ``results/``). A page names
the file and the command that makes it::

    ```{runoutput} claims_default.md
    :command: make reproduce
    ```

and the build puts the file into the page with a provenance line: the date and revision
of the commit that last changed the file (``git log --follow``, a pure rename skipped),
a note when the working tree holds another version, and the machine, date, revision or
command the file itself carries (a ``machine:`` line of a Markdown file, a ``machine``
column of a CSV file with one value, a ``machine`` key of a JSON object). When the file
is missing, the page says so in an admonition, with the command to run, and shows no
number: the build does not warn, so a manual built with ``-W`` stays buildable while a
run output is still to come.

How a file is shown, by its suffix:

- ``.md``: parsed as MyST Markdown into the page; its headings become rubrics (bold
  headings that stay out of the table of contents);
- ``.png``, ``.jpg``, ``.svg``: an image (``:alt:``, ``:width:``, and ``:caption:`` for a
  figure);
- ``.csv``: a table of every column (``:columns:`` picks and orders them); with
  ``:ratio-against: COLUMN=VALUE,KEY,MEASURE`` a column ``VALUE / row`` is added: for each
  row, MEASURE of the row whose COLUMN is VALUE and whose KEY equals this row's KEY,
  divided by this row's MEASURE (a measure written ``a-b`` is a range and gives a range);
- ``.json``: a list of records (or an object holding one under ``records``, ``results``
  or ``runs``, or one JSON object per line) as a table of their scalar keys; the object's
  own scalar keys go into the provenance line;
- anything else: a literal block.
"""
from __future__ import annotations

import csv
import io
import html
import json
import os
import re
import subprocess
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".svg", ".gif"}
MISSING = "this run output is missing"


# ---------------------------------------------------------------------------- provenance

def git_provenance(path: Path, repo: Path) -> dict:
    """``{'date', 'revision', 'subject', 'dirty'}`` of the last commit that changed the
    file's content (renames followed, a pure rename skipped); ``{}`` outside git."""
    try:
        rel = path.resolve().relative_to(repo.resolve()).as_posix()
    except ValueError:
        return {}
    try:
        log = subprocess.run(
            ["git", "-C", str(repo), "log", "--follow", "--find-renames", "--format=%x00%h%x09%ad%x09%s",
             "--date=short", "--name-status", "--", rel],
            capture_output=True, text=True, timeout=60)
        status = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--", rel],
                                capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return {}
    if log.returncode != 0:
        return {}
    found = {}
    for entry in log.stdout.split("\x00"):
        lines = [ln for ln in entry.splitlines() if ln.strip()]
        if not lines:
            continue
        rev, date, subject = (lines[0].split("\t", 2) + ["", ""])[:3]
        changes = [ln.split("\t")[0] for ln in lines[1:]]
        if changes and all(c == "R100" for c in changes):
            continue  # moved, not changed: the content is older
        found = {"revision": rev, "date": date, "subject": subject}
        break
    found["dirty"] = bool(status.stdout.strip())
    return found


def carried_provenance(path: Path) -> dict:
    """What the file says about its own run: machine, date, revision, command
    (leakdem.io.carried_provenance, which ``leakdem study --provenance`` lists too)."""
    from leakdem.io import carried_provenance as carried
    return carried(path)


# ---------------------------------------------------------------------------- readers

def _json(path: Path):
    text = path.read_text()
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return [json.loads(ln) for ln in text.splitlines() if ln.strip().startswith("{")]


def _records(data) -> list[dict]:
    if isinstance(data, dict):
        for key in ("records", "results", "runs"):
            if isinstance(data.get(key), list):
                return [r for r in data[key] if isinstance(r, dict)]
        return [data]
    if isinstance(data, list):
        return [r for r in data if isinstance(r, dict)]
    return []


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _cell(v) -> str:
    if isinstance(v, float):
        v = format(v, ".4g")
    elif isinstance(v, (dict, list)):
        v = json.dumps(v)
    return str(v).replace("|", "\\|").replace("\n", " ")


def markdown_table(header: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines


def _range(text: str):
    """``'15.4-20.0'`` -> (15.4, 20.0); ``'6.57'`` -> (6.57, 6.57); None if not a number."""
    m = re.fullmatch(r"\s*([0-9.eE+]+)\s*(?:-\s*([0-9.eE+]+))?\s*", str(text))
    if not m:
        return None
    lo = float(m.group(1))
    return lo, float(m.group(2)) if m.group(2) else lo


def ratio_column(rows: list[dict], spec: str) -> tuple[str, list[str]]:
    """The ``:ratio-against:`` column: its title and one cell per row."""
    try:
        match, key, measure = [s.strip() for s in spec.split(",")]
        col, value = [s.strip() for s in match.split("=", 1)]
    except ValueError:
        raise ValueError(f"ratio-against {spec!r}: expected COLUMN=VALUE,KEY,MEASURE") from None
    cells = []
    for row in rows:
        anchor = next((r for r in rows if r.get(col) == value and r.get(key) == row.get(key)), None)
        a, b = (_range(anchor[measure]) if anchor else None), _range(row.get(measure, ""))
        if not a or not b or row.get(col) == value or not b[0] > 0:
            cells.append("")
            continue
        lo, hi = a[0] / b[1], a[1] / b[0]
        cells.append(f"{lo:.1f}x" if f"{lo:.1f}" == f"{hi:.1f}" else f"{lo:.1f}-{hi:.1f}x")
    return f"{value} / this", cells


def markdown_body(text: str) -> list[tuple[str, str]]:
    """The Markdown split at its headings, outside code fences: ``[('md', chunk) |
    ('heading', title)]``."""
    parts, chunk, fence = [], [], None
    for line in text.splitlines():
        stripped = line.lstrip()
        if fence is None and re.match(r"(```|~~~)", stripped):
            fence = stripped[:3]
        elif fence is not None and stripped.startswith(fence):
            fence = None
        elif fence is None and re.match(r"#{1,6}\s", stripped):
            if chunk:
                parts.append(("md", "\n".join(chunk)))
            parts.append(("heading", stripped.lstrip("#").strip()))
            chunk = []
            continue
        chunk.append(line)
    if chunk:
        parts.append(("md", "\n".join(chunk)))
    return parts


# ---------------------------------------------------------------------------- directive

class RunOutput(SphinxDirective):
    """``{runoutput} NAME``: the run output ``docs/runs/NAME`` with its provenance, or an
    admonition saying it is missing and which command makes it."""

    required_arguments = 1
    optional_arguments = 0
    has_content = False
    option_spec = {
        "command": directives.unchanged_required,
        "made-by": directives.unchanged_required,
        "alt": directives.unchanged,
        "caption": directives.unchanged,
        "width": directives.unchanged,
        "columns": directives.unchanged,
        "ratio-against": directives.unchanged,
        # A Markdown run output's sections from this heading on (its start, case-insensitive)
        # are folded, each under its own title, so a long table opens on its summary.
        "fold-from": directives.unchanged,
    }

    def run(self):
        cfg = self.env.config
        runs = Path(cfg.runoutput_dir)
        name = self.arguments[0]
        path = runs / name
        self.env.note_dependency(str(path))
        command = self.options.get("command", "")
        made_by = self.options.get("made-by", "")
        try:  # the file as the repository names it (docs/runs/NAME)
            shown = path.resolve().relative_to(Path(cfg.runoutput_repo).resolve()).as_posix()
        except ValueError:
            shown = str(path)
        if not path.is_file():
            logger.info(f"run output missing: {shown} (page {self.env.docname})")
            return [self._missing(shown, command, made_by)]
        body = self._render(path)
        box = nodes.container(classes=["runoutput"])
        box += self._provenance(path, shown, command)
        box += body
        return [box]

    # -- pieces

    def _missing(self, shown, command, made_by=""):
        adm = nodes.admonition(classes=["warning", "runoutput-missing"])
        adm += nodes.title(text="Run output missing")
        para = nodes.paragraph()
        para += nodes.Text(f"{MISSING}: ")
        para += nodes.literal(text=shown)
        para += nodes.Text(". Run ")
        if command:
            para += nodes.literal(text=command)
        else:
            para += nodes.Text(made_by or "the run that writes it")
        para += nodes.Text(" to produce it, then ")
        para += nodes.literal(text="make docs-figures")
        para += nodes.Text(" to copy it here from results/.")
        adm += para
        return adm

    def _provenance(self, path, shown, command):
        git = git_provenance(path, Path(self.env.config.runoutput_repo))
        own = carried_provenance(path)
        para = nodes.paragraph(classes=["runoutput-provenance"])
        em = nodes.emphasis()
        para += em
        em += nodes.Text("Run output ")
        em += nodes.literal(text=shown)
        if git.get("revision"):
            em += nodes.Text(f", committed {git['date']} at revision {git['revision']}")
            if git.get("dirty"):
                em += nodes.Text(" (the working tree holds a newer version)")
        else:
            em += nodes.Text(", not committed yet")
        extras = [f"{k} {own[k]}" for k in ("date", "revision", "machine") if own.get(k)]
        if extras:
            em += nodes.Text("; the run's own record: " + ", ".join(extras))
        if not own.get("machine"):
            em += nodes.Text("; the file names no machine")
        run_cmd = own.get("command") or command
        if run_cmd:
            em += nodes.Text("; made by ")
            em += nodes.literal(text=run_cmd)
        elif self.options.get("made-by"):
            em += nodes.Text(f"; made by {self.options['made-by']}")
        em += nodes.Text(".")
        return para

    def _parse_markdown(self, text: str) -> list[nodes.Node]:
        holder = nodes.container()
        self.state.nested_parse(StringList(text.splitlines(), source=self.env.docname),
                                self.content_offset, holder)
        return list(holder.children)

    def _render(self, path: Path) -> list[nodes.Node]:
        suffix = path.suffix.lower()
        if suffix in IMAGE_SUFFIXES:
            return self._image(path)
        if suffix == ".md":
            out, folding, open_fold = [], self.options.get("fold-from", "").strip().lower(), False
            for kind, text in markdown_body(path.read_text()):
                if kind == "heading" and folding and (open_fold or text.lower().startswith(folding)):
                    if open_fold:
                        out.append(nodes.raw("", "</details>", format="html"))
                    out.append(nodes.raw("", f'<details class="runoutput-fold"><summary>{html.escape(text)}</summary>',
                                         format="html"))
                    open_fold = True
                    continue
                out += [nodes.rubric(text=text)] if kind == "heading" else self._parse_markdown(text)
            if open_fold:
                out.append(nodes.raw("", "</details>", format="html"))
            return out
        if suffix == ".csv":
            rows = _csv(path)
            header = [c.strip() for c in self.options.get("columns", "").split(",") if c.strip()] \
                or (list(rows[0]) if rows else [])
            table = [[r.get(c, "") for c in header] for r in rows]
            if self.options.get("ratio-against"):
                title, cells = ratio_column(rows, self.options["ratio-against"])
                header = header + [title]
                table = [row + [c] for row, c in zip(table, cells)]
            return self._parse_markdown("\n".join(markdown_table(header, table)))
        if suffix == ".json":
            recs = _records(_json(path))
            keys = []
            for r in recs:
                keys += [k for k, v in r.items() if k not in keys and not isinstance(v, (dict, list))]
            wanted = [c.strip() for c in self.options.get("columns", "").split(",") if c.strip()]
            keys = [k for k in wanted if k in keys] or keys
            return self._parse_markdown("\n".join(markdown_table(keys, [[r.get(k, "") for k in keys] for r in recs])))
        return [nodes.literal_block(text=path.read_text(errors="replace"))]

    def _image(self, path: Path):
        docdir = Path(self.env.doc2path(self.env.docname)).parent
        uri = Path(os.path.relpath(path, docdir)).as_posix()
        img = nodes.image(uri=uri, alt=self.options.get("alt", path.stem))
        # A width (the column's, unless given) makes Sphinx link the picture to its full-size
        # file (html_scaled_image_link), so a figure can be opened at full size.
        img["width"] = self.options.get("width") or "100%"
        if not self.options.get("caption"):
            return [img]
        fig = nodes.figure()
        fig += img
        fig += nodes.caption(text=self.options["caption"])
        return [fig]


def setup(app):
    here = Path(app.confdir)
    app.add_config_value("runoutput_dir", str(here.parent / "runs"), "env")
    app.add_config_value("runoutput_repo", str(here.parents[1]), "env")
    app.add_directive("runoutput", RunOutput)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
