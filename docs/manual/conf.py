"""Sphinx configuration of the leakdem manual (``make docs``: docs/_build/html).

Sources are Markdown (MyST). Measured numbers and figures come from the run outputs in
docs/runs/ through the ``runoutput`` directive (``_ext/runoutput.py``); the configuration
reference is the table ``python -m leakdem.docs`` writes into configuration.md.
"""
from __future__ import annotations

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
napoleon_use_ivar = True  # NamedTuple fields: documented once, as the class members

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


def setup(app):
    app.connect("source-read", _optional_pages)
    app.connect("env-get-outdated", _reread_front_page)
