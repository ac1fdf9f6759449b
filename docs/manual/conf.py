"""Sphinx configuration of the leakdem manual (``make docs``: docs/_build/html).

Sources are Markdown (MyST). Measured numbers and figures come from the run outputs in
docs/runs/ through the ``runoutput`` directive (``_ext/runoutput.py``); the configuration
reference is the table ``python -m leakdem.docs`` writes into configuration.md.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(ROOT / "src"))  # the API pages import leakdem from this checkout

import leakdem  # noqa: E402

project = "leakdem"
author = "the leakdem authors"
copyright = "the leakdem authors, MIT licence"
version = release = leakdem.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax served from the build itself: the pages need no network
    "runoutput",
    "configtable",
    "studytable",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext"]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = True
# A class's fields are documented once, in its "Variables" list (its docstring's
# Attributes section): see _split_grouped_fields, _drop_field_aliases and
# _drop_repeated_parameters below.
napoleon_use_ivar = True

runoutput_dir = str(ROOT / "docs" / "runs")
runoutput_repo = str(ROOT)

html_theme = "furo"
html_title = f"leakdem {release}"
html_static_path = ["_static"]
html_css_files = ["runoutput.css"]
html_last_updated_fmt = None
html_show_sourcelink = False

# Pages written alongside the manual that join its table of contents once they exist
# (in the Reference section, after developers): a missing one is no warning, a present
# one is no orphan. The front page is re-read on every build, so one that appears
# between two builds is picked up.
OPTIONAL_PAGES = ["robustness"]


def _optional_pages(app, docname, source):
    if docname != root_doc:
        return
    present = "".join(f"{p}\n" for p in OPTIONAL_PAGES if (HERE / f"{p}.md").is_file())
    source[0] = source[0].replace("\ndevelopers\n```", f"\ndevelopers\n{present}```", 1)


def _reread_front_page(app, env, added, changed, removed):
    return [root_doc]


# Field markers whose argument names one object (napoleon's output for the sections
# Attributes, Parameters, Other Parameters and Keyword Arguments).
_NAMED_FIELDS = ("ivar", "var", "cvar", "vartype", "param", "parameter", "arg", "argument", "key", "keyword",
                 "kwarg", "kwparam", "type")
_GROUPED_FIELD = re.compile(r"^(\s*):(" + "|".join(_NAMED_FIELDS) + r") ([\w*]+(?:\s*,\s*[\w*]+)+):(.*)$")
_VARIABLE_FIELDS = ("ivar", "var", "cvar")


def _split_grouped_fields(app, what, name, obj, options, lines):
    """``a, b : float`` in a numpy docstring becomes one field per name.

    Napoleon writes such an entry as ``:ivar a, b:`` and Sphinx reads the words before
    the last as a type, so it shows as "b (a,)". Each name gets its own field (with the
    description and the type of the group) and shows under its own name."""
    out, i = [], 0
    while i < len(lines):
        m = _GROUPED_FIELD.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent, kind, names, first = m.groups()
        body = []
        i += 1
        while i < len(lines) and lines[i].strip() and \
                len(lines[i]) - len(lines[i].lstrip()) > len(indent) and not lines[i].lstrip().startswith(":"):
            body.append(lines[i])
            i += 1
        for one in re.split(r"\s*,\s*", names):
            out.append(f"{indent}:{kind} {one}:{first}")
            out.extend(body)
    lines[:] = out


def _drop_field_aliases(app, what, name, obj, skip, options):
    """The members ``collections.namedtuple`` makes for its fields carry the docstring
    "Alias for field number N": the fields are documented in the class's own list, so
    these members are left out."""
    doc = getattr(obj, "__doc__", None)
    if isinstance(doc, str) and re.fullmatch(r"Alias for field number \d+", doc.strip()):
        return True
    return None


def _drop_repeated_parameters(app, domain, objtype, contentnode):
    """A class documents its fields in "Variables"; autodoc's type hints would list them
    again, undocumented, under "Parameters" (a dataclass's or NamedTuple's constructor
    takes every field). Those repeats are removed; a parameter the docstring describes
    itself is kept."""
    if domain != "py" or objtype not in ("class", "exception"):
        return
    from docutils import nodes

    for field_list in [n for n in contentnode.children if isinstance(n, nodes.field_list)]:
        fields = [f for f in field_list.children if isinstance(f, nodes.field)]
        variables = set()
        for f in fields:
            parts = f[0].astext().split()
            if len(parts) >= 2 and parts[0] in _VARIABLE_FIELDS:
                variables.add(parts[-1])
        if not variables:
            continue
        described = {f[0].astext().split()[-1] for f in fields
                     if f[0].astext().split()[0] == "param" and f[1].astext().strip()}
        for f in fields:
            parts = f[0].astext().split()
            if len(parts) >= 2 and parts[0] in ("param", "type") and parts[-1] in variables \
                    and parts[-1] not in described:
                field_list.remove(f)
        if not any(isinstance(f, nodes.field) for f in field_list.children):
            field_list.parent.remove(field_list)


def setup(app):
    app.connect("source-read", _optional_pages)
    app.connect("env-get-outdated", _reread_front_page)
    app.connect("autodoc-process-docstring", _split_grouped_fields, priority=600)  # after napoleon's
    app.connect("autodoc-skip-member", _drop_field_aliases)
    app.connect("object-description-transform", _drop_repeated_parameters, priority=600)  # after autodoc's
