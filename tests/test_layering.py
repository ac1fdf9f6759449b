"""The package's layers import downwards only (read from the source with ``ast``).

From the bottom: errors, naming, io and the engine, seepage and measurement packages;
config; artefacts (kinds, the one opener, the shear and calibration layouts); the scenes;
export and report, which read artefacts and never run a scene; the command line on top,
which nothing imports.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "src" / "leakdem"


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports() -> dict[str, set[str]]:
    """``{module: {leakdem modules it imports, at any depth of its code}}``."""
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        mod = _module(path)
        package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
        found = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                if target == "leakdem" or target.startswith("leakdem."):
                    found.add(target)
                    # from . import x / from leakdem import x: x may be a module
                    found.update(f"{target}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.startswith("leakdem"))
        out[mod] = found
    return out


IMPORTS = imports()


def _within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def _violations(importers, forbidden):
    bad = []
    for mod, targets in IMPORTS.items():
        if not any(_within(mod, p) for p in importers):
            continue
        for t in targets:
            if any(_within(t, f) for f in forbidden) and not any(_within(mod, f) for f in forbidden):
                bad.append(f"{mod} imports {t}")
    return sorted(bad)


RULES = [
    # (importers, what they must not import, why)
    (["leakdem.dem", "leakdem.seepage", "leakdem.measure"],
     ["leakdem.config", "leakdem.artefacts", "leakdem.scenes", "leakdem.export", "leakdem.report", "leakdem.cli",
      "leakdem.verify"],
     "kernels, seepage and measurements import nothing above them"),
    (["leakdem.naming", "leakdem.errors", "leakdem.io", "leakdem.helpformat"],
     ["leakdem.config", "leakdem.artefacts", "leakdem.scenes", "leakdem.export", "leakdem.report", "leakdem.cli"],
     "naming and writing helpers are below every user"),
    (["leakdem.config"], ["leakdem.artefacts", "leakdem.scenes", "leakdem.export", "leakdem.report", "leakdem.cli"],
     "config knows no artefact, scene, export or report"),
    (["leakdem.artefacts"], ["leakdem.scenes", "leakdem.export", "leakdem.report", "leakdem.cli"],
     "artefacts are read and written below the scenes and their readers"),
    (["leakdem.export", "leakdem.report"], ["leakdem.scenes", "leakdem.cli"],
     "export and report read artefacts and never import scenes or the command line"),
    (["leakdem.verify"], ["leakdem.config", "leakdem.artefacts", "leakdem.scenes", "leakdem.export",
                          "leakdem.report", "leakdem.cli"],
     "the verification gallery builds its scenes from the engine, seepage and measurement API only"),
    (["leakdem.config", "leakdem.artefacts", "leakdem.scenes", "leakdem.export", "leakdem.report"],
     ["leakdem.verify"], "only the command line runs the verification gallery"),
    ([""], ["leakdem.cli"], "nothing imports the command line"),
]


@pytest.mark.parametrize("importers, forbidden, why", RULES, ids=[r[2] for r in RULES])
def test_imports_run_downwards(importers, forbidden, why):
    importers = importers if importers != [""] else ["leakdem"]
    assert _violations(importers, forbidden) == [], why


def test_the_rules_see_a_violation():
    """The parser finds relative and absolute imports, inside functions too."""
    assert "leakdem.scenes.bed" in IMPORTS["leakdem.scenes.case"]
    assert any(_within(t, "leakdem.report") for t in IMPORTS["leakdem.cli.report"])
    IMPORTS["leakdem.report.figures"].add("leakdem.scenes.shear")
    try:
        assert _violations(["leakdem.report"], ["leakdem.scenes"]) == ["leakdem.report.figures imports leakdem.scenes.shear"]
    finally:
        IMPORTS["leakdem.report.figures"].discard("leakdem.scenes.shear")


def test_one_artefact_opener():
    """Every reader opens artefacts through leakdem.artefacts.open_artefact: no module but
    it checks an artefact's kind attribute by hand (the speed/accuracy study reads its own
    case files)."""
    own = {"leakdem.artefacts", "leakdem.studies.convergence"}
    hand = []
    for path in sorted(ROOT.rglob("*.py")):
        if _module(path) in own:
            continue
        if 'attrs.get("kind")' in path.read_text():
            hand.append(_module(path))
    assert hand == [], hand
