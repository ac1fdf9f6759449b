"""No import of the package runs up its layers (read from the source with ``ast``).

Every module of ``src/leakdem`` belongs to one layer (``LAYERS``, by module prefix, the
longest prefix deciding), and each layer may import only the layers ``ALLOWED`` names for
it. The imports are read at every depth of a module's code (inside functions too), in
both forms, absolute (``leakdem.x``) and relative (``from ..x import y``), and
``importlib.import_module`` / ``__import__`` of a constant name. Nothing in the package
imports the workflow or snakemake (``FORBIDDEN_OUTSIDE``): the workflow sits on top and
calls the package through the command line and its ``FIGURES`` / profile helpers.

The layers are drawn in the manual (``docs/manual/developers.md``, "Layers"). The checker
is run on a fake package in a temporary folder too, with one bad import of each kind, so
that this test can fail.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = "leakdem"
ROOT = Path(__file__).resolve().parents[1] / "src" / PACKAGE

# Module prefixes (relative to the package; "" is the package's own __init__) -> layer.
LAYERS = {
    # base: plain helpers every layer shares, importing only each other: the errors, names,
    # the defects' geometry, writing and provenance (io), the kernel cache's folder,
    # interrupts, progress bars and the help formatter.
    "": "base", "_kernel_cache": "base", "errors": "base", "naming": "base", "defects": "base",
    "io": "base", "interrupt": "base", "progress": "base", "helpformat": "base",
    # kernel: the compiled (numba) contact kernels of the engine, self-contained: the
    # geometry, the contact laws, the force kernels and the cell partition.
    "dem.geometry": "kernel", "dem.law": "kernel", "dem.kernels": "kernel", "dem.partition": "kernel",
    # engine: the DEM engine around the kernels (particles, walls, contact models, the
    # simulation, scene observers, packing); the only way into the kernel.
    "dem": "engine",
    # seepage: the FiPy Darcy solver, meshes, porosity and the coupling parameters; no DEM.
    "seepage": "seepage",
    # measure: pure numpy measurements on positions, contacts and fields.
    "measure": "measure",
    # config: the run's settings (dataclasses, limits, choices), the schema's table and
    # agreement (docs.py) and the profile guards of the workflow (profiles.py).
    "config": "config", "docs": "config", "profiles": "config",
    # artefacts: the artefact kinds, layouts, writers and the one opener.
    "artefacts": "artefacts",
    # scenes: what runs a scene (bed, case, shear, calibration) and records it.
    "scenes": "scenes",
    # export: artefacts to VTK and summaries; reads artefacts, runs no scene.
    "export": "export",
    # report: the reproduction's report: claims, figures, tables from artefacts; runs no scene.
    "report": "report",
    # studies: every study beside the reproduction (convergence, ladders, time law, anchor,
    # sweep, model reading, PFC circles, claims compared, inlet, jamming, fluid mesh,
    # shoulder height, the default run's record) and their registry with `leakdem study`;
    # they read the report's artefact readers and claims, and some run scenes of their own.
    "studies": "studies",
    # verify: the verification gallery, built on the engine, seepage and measurements only.
    "verify": "verify",
    # bench: the throughput benchmarks, on a bed and case of the scenes.
    "bench": "bench",
    # cli: the command line, on top; no layer imports it.
    "cli": "cli",
}

# layer -> the layers it may import (its own included).
BELOW_SCENES = {"artefacts", "config", "engine", "seepage", "measure", "base"}
ALLOWED = {
    "base": {"base"},
    "kernel": {"kernel"},
    "engine": {"engine", "kernel", "base"},
    "seepage": {"seepage", "base"},
    "measure": {"measure", "base"},
    "config": {"config", "engine", "seepage", "base"},
    "artefacts": {"artefacts", "config", "base"},
    "scenes": {"scenes"} | BELOW_SCENES,
    "export": {"export"} | BELOW_SCENES,
    "report": {"report", "artefacts", "config", "measure", "base"},
    "verify": {"verify", "engine", "seepage", "measure", "base"},
    "bench": {"bench", "scenes"} | BELOW_SCENES,
    "studies": {"studies", "report", "scenes"} | BELOW_SCENES,
    "cli": {"cli", "bench", "verify", "report", "studies", "export", "scenes"} | BELOW_SCENES,
}

# Top-level names no module of the package may import.
FORBIDDEN_OUTSIDE = ("snakemake", "workflow")


def module_name(path: Path, root: Path, package: str) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts and parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([package] + parts)


def modules(root: Path, package: str) -> dict[str, Path]:
    """``{dotted module name: its file}`` of every module under ``root``."""
    return {module_name(p, root, package): p for p in sorted(root.rglob("*.py")) if "__pycache__" not in p.parts}


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute name of ``from <level dots><name> import ...`` in ``module``."""
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        if level - 1 >= len(base):
            raise ValueError(f"{module}: relative import beyond the top package")
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def imports_of(module: str, path: Path, known: set[str]) -> list[tuple[str, int]]:
    """``[(imported name, line)]``: every import of ``path``'s code, at any depth. ``from
    X import y`` names the module ``X.y`` where that is a module, else ``X``."""
    is_package = path.name == "__init__.py"
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, is_package, node.level, node.module) if node.level else (node.module or "")
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.append((sub if sub in known else target, node.lineno))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if called in ("import_module", "__import__"):
                name = node.args[0].value
                if name.startswith("."):
                    level = len(name) - len(name.lstrip("."))
                    name = _resolve(module, is_package, level, name.lstrip(".") or None)
                found.append((name, node.lineno))
    return found


def layer_of(module: str, package: str, layers: dict[str, str]) -> str | None:
    rel = module[len(package) + 1:] if module != package else ""
    best = None
    for prefix, layer in layers.items():
        if rel == prefix or (prefix and rel.startswith(prefix + ".")):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, layer)
    return best[1] if best else None


def violations(root: Path, package: str, layers=LAYERS, allowed=ALLOWED,
               forbidden=FORBIDDEN_OUTSIDE) -> list[str]:
    """Every import of the tree at ``root`` (the package ``package``) that its layer may
    not make, and every module that belongs to no layer; sorted, one line each."""
    mods = modules(root, package)
    known = set(mods)
    bad = []
    for mod, path in mods.items():
        layer = layer_of(mod, package, layers)
        if layer is None:
            bad.append(f"{mod} belongs to no layer (add it to LAYERS)")
            continue
        for name, line in imports_of(mod, path, known):
            top = name.split(".")[0]
            where = f"{path.relative_to(root.parent)}:{line}"
            if top in forbidden:
                bad.append(f"{where}: {mod} ({layer}) imports {name}: the package never imports the workflow")
            elif top == package:
                to = layer_of(name, package, layers)
                if to is None:
                    bad.append(f"{where}: {mod} ({layer}) imports {name}, which belongs to no layer")
                elif to not in allowed[layer]:
                    bad.append(f"{where}: {mod} ({layer}) imports {name} ({to}): {layer} may import only "
                               f"{', '.join(sorted(allowed[layer]))}")
    return sorted(bad)


def test_the_table_is_layered():
    """Each layer names only known layers, itself included, and the table has no cycle:
    the layers stack."""
    assert set(LAYERS.values()) == set(ALLOWED)
    for layer, ok in ALLOWED.items():
        assert layer in ok and ok <= set(ALLOWED), layer
    state = {}

    def visit(layer, path):
        if state.get(layer) == "done":
            return
        assert state.get(layer) != "open", f"the allowed imports form a cycle: {' -> '.join(path + [layer])}"
        state[layer] = "open"
        for below in ALLOWED[layer] - {layer}:
            visit(below, path + [layer])
        state[layer] = "done"
    for layer in ALLOWED:
        visit(layer, [])


def test_no_import_runs_up_the_layers():
    assert modules(ROOT, PACKAGE), ROOT
    assert violations(ROOT, PACKAGE) == []


def test_the_parser_reads_the_package():
    """Relative and absolute forms, imports inside functions, ``from . import module``."""
    known = set(modules(ROOT, PACKAGE))
    got = {n for n, _ in imports_of("leakdem.dem.simulation", ROOT / "dem" / "simulation.py", known)}
    assert {"leakdem.defects", "leakdem.errors", "leakdem.dem.kernels", "leakdem.dem.model"} <= got
    # a relative import inside a function (the checkpoint's entry points)
    assert "leakdem.dem.checkpoint" in got
    # cli/report.py imports the figures inside its functions.
    got = {n for n, _ in imports_of("leakdem.cli.report", ROOT / "cli" / "report.py", known)}
    assert "leakdem.report.figures" in got
    assert layer_of("leakdem.dem.kernels", PACKAGE, LAYERS) == "kernel"
    assert layer_of("leakdem.dem.simulation", PACKAGE, LAYERS) == "engine"
    assert layer_of("leakdem", PACKAGE, LAYERS) == "base"
    assert layer_of("leakdem.report.figures.common", PACKAGE, LAYERS) == "report"


FAKE = {
    "__init__.py": "from . import _kernel_cache\n",
    "_kernel_cache.py": "",
    "errors.py": "",
    "io.py": "from . import __version__\n",
    "dem/__init__.py": "from .simulation import Simulation\n",
    "dem/kernels.py": "from .law import force\n",
    "dem/law.py": "def force():\n    pass\n",
    "dem/simulation.py": "from .. import io\nfrom ..errors import X\nfrom . import kernels\n",
    "seepage/__init__.py": "",
    "seepage/darcy.py": "import leakdem.errors\n",
    "measure/__init__.py": "",
    "config.py": "from .dem import Simulation\nfrom .seepage import darcy\n",
    "artefacts/__init__.py": "from ..config import X\n",
    "scenes/__init__.py": "",
    "scenes/case.py": "from ..dem import Simulation\nfrom ..artefacts import X\nfrom leakdem.measure import y\n",
    "report/__init__.py": "",
    "report/figures/__init__.py": "from .common import FIGURES\n",
    "report/figures/common.py": "from ...artefacts import X\nfrom ... import measure\n",
    "cli/__init__.py": "from ..report.figures import FIGURES\nfrom ..scenes import case\n",
}

BAD = [
    # (file, an import it must not make, what the checker says)
    ("dem/simulation.py", "def f():\n    from ..seepage import darcy\n",
     "leakdem.dem.simulation (engine) imports leakdem.seepage.darcy (seepage)"),
    ("dem/kernels.py", "from .simulation import Simulation\n",
     "leakdem.dem.kernels (kernel) imports leakdem.dem.simulation (engine)"),
    ("seepage/darcy.py", "import leakdem.dem.simulation\n",
     "leakdem.seepage.darcy (seepage) imports leakdem.dem.simulation (engine)"),
    ("scenes/case.py", "def f():\n    from leakdem.report.figures import FIGURES\n",
     "leakdem.scenes.case (scenes) imports leakdem.report.figures (report)"),
    ("report/figures/common.py", "from ...scenes import case\n",
     "leakdem.report.figures.common (report) imports leakdem.scenes.case (scenes)"),
    ("report/figures/common.py", "def f():\n    from ... import cli\n",
     "leakdem.report.figures.common (report) imports leakdem.cli (cli)"),
    ("measure/__init__.py", "import importlib\nimportlib.import_module('leakdem.scenes.case')\n",
     "leakdem.measure (measure) imports leakdem.scenes.case (scenes)"),
    ("scenes/case.py", "def f():\n    import snakemake\n",
     "leakdem.scenes.case (scenes) imports snakemake: the package never imports the workflow"),
    ("cli/__init__.py", "from workflow import rules\n",
     "leakdem.cli (cli) imports workflow: the package never imports the workflow"),
]


def _fake(tmp_path, extra=None) -> Path:
    root = tmp_path / PACKAGE
    for rel, text in FAKE.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    for rel, text in (extra or {}).items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(p.read_text() + text if p.exists() else text)
    return root


def test_a_clean_fake_package_passes(tmp_path):
    assert violations(_fake(tmp_path), PACKAGE) == []


@pytest.mark.parametrize("rel, bad, said", BAD, ids=[f"{r}: {b.splitlines()[-1].strip()}" for r, b, _ in BAD])
def test_the_checker_catches_a_bad_import(tmp_path, rel, bad, said):
    found = violations(_fake(tmp_path, {rel: bad}), PACKAGE)
    assert len(found) == 1 and said in found[0], found
    assert found[0].startswith(f"{PACKAGE}/{rel}:")


def test_the_checker_catches_a_module_without_a_layer(tmp_path):
    found = violations(_fake(tmp_path, {"newthing.py": "", "scenes/case.py": "from .. import newthing\n"}), PACKAGE)
    assert found == ["leakdem.newthing belongs to no layer (add it to LAYERS)",
                     f"{PACKAGE}/scenes/case.py:4: leakdem.scenes.case (scenes) imports leakdem.newthing, "
                     "which belongs to no layer"]
