"""The verification gallery: canonical scenes, each measured against its law.

One module per scene, each with ``run(quick, out_dir, seed) -> list[Row]`` that builds
its scene from the engine's public API (``leakdem.dem``) or the seepage solver
(``leakdem.seepage``), writes one plot into ``out_dir`` and returns its rows. ``SCENES``
is the registry, in the order the table lists them; ``leakdem verify`` runs it.
"""
from __future__ import annotations

import importlib
import time
from pathlib import Path

from ..errors import ConfigError
from .table import Row, write_table

# name -> module (one module per scene).
SCENES = {
    "restitution": "restitution",
    "incline": "incline",
    "darcy_layers": "darcy_layers",
    "potential_flow": "potential_flow",
    "fluidisation": "fluidisation",
    "silo": "silo",
    "trapdoor": "trapdoor",
    "repose": "repose",
}


def scene_module(name):
    if name not in SCENES:
        raise ConfigError("verify.scene", name, f"one of {list(SCENES)}")
    return importlib.import_module(f".{SCENES[name]}", __name__)


def run_gallery(out_dir, quick=False, scenes=None, seed=1, log=None):
    """Run ``scenes`` (default all), write the table and plots into ``out_dir``; return
    ``(rows, wall_seconds per scene)``. Every name is checked before anything runs."""
    names = list(SCENES) if not scenes else list(scenes)
    mods = [scene_module(n) for n in names]
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError("verify.seed", seed, "an integer seed")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows, walls = [], {}
    for name, mod in zip(names, mods):
        t0 = time.perf_counter()
        got = mod.run(quick=quick, out_dir=out_dir, seed=seed)
        walls[name] = time.perf_counter() - t0
        if log:
            log(f"{name}: {len(got)} rows, {walls[name]:.1f} s")
        rows += got
    setting = "quick" if quick else "full"
    total = sum(walls.values())
    import numba

    from ..io import run_output_header
    command = (f"leakdem verify --out {out_dir}" + (" --quick" if quick else "")
               + (f" --scenes {','.join(names)}" if scenes else "") + (f" --seed {seed}" if seed != 1 else ""))
    threads = numba.get_num_threads()
    header = (f"# leakdem verify ({setting} setting, seed {seed})\n\n" + "\n".join(run_output_header(command))
              + f"\nWall time {total:.0f} s on {threads} engine thread{'' if threads == 1 else 's'}: "
              + ", ".join(f"{n} {w:.0f} s" for n, w in walls.items()) + ".")
    write_table(rows, out_dir, header)
    return rows, walls


__all__ = ["SCENES", "Row", "run_gallery", "scene_module", "write_table"]
