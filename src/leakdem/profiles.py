"""Guards of a profile's results folder: a finished run is never replaced by accident.

A profile writes everything under ``results/<profile>/`` and records its effective
configuration there (``config.yaml``). Two mistakes would silently replace a finished
reproduction: a profile file that leaves ``profile:`` out (it then takes the schema's
``default`` and lands in the default run's folder), and a profile whose settings differ
from those of the artefacts already in its folder. Both are refused before any job is
planned; the user asks for a replacement with ``--config overwrite=true``.
"""
from __future__ import annotations

import json
from pathlib import Path

import yaml

from .errors import ConfigError

__all__ = ["require_profile_name", "check_results_folder", "settings_differences", "schema_defaults", "IGNORED_KEYS",
           "OVERWRITE_KEY"]

OVERWRITE_KEY = "overwrite"
# Keys that change no artefact: engine threads (results are thread-count independent,
# tested), the free-text description and the overwrite request itself.
# The ladder is a study whose runs record their own settings (workflow/rules/ladder.smk):
# planning it anew changes no artefact of the profile's own.
IGNORED_KEYS = ("dem.threads", "description", "ladder", OVERWRITE_KEY)


def require_profile_name(raw: dict, source: str) -> None:
    """Refuse a profile file without ``profile:``; ``raw`` is the config before defaults."""
    if "profile" not in raw:
        raise ConfigError(
            "profile", None,
            f"a profile name in {source}: a profile is complete on its own, so without "
            "'profile:' every key it leaves out takes the schema default and its results would "
            "land in results/default/, replacing the default reproduction. Start from a copy of "
            "config/config.yaml and give it its own 'profile: NAME' (results go to results/NAME/)")


def _flatten(d, prefix=""):
    out = {}
    for k, v in (d or {}).items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v:
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def schema_defaults(schema_path=None) -> dict:
    """``{key: default}`` of the workflow schema's documented keys (the README table's;
    empty if the schema is not there)."""
    from .docs import SCHEMA, _leaves
    path = Path(schema_path) if schema_path is not None else SCHEMA
    if not path.exists():
        return {}
    schema = yaml.safe_load(path.read_text()) or {}
    out = {key: node["default"] for key, node in _leaves(schema) if "default" in node}
    # A case's own keys, as cases.*.<key> (a record made before a key existed lacks it).
    from .docs import _case_properties
    out.update({f"cases.*.{k}": node["default"] for k, node in _case_properties(schema).items() if "default" in node})
    return out


def settings_differences(old: dict, new: dict, ignore=IGNORED_KEYS,
                         defaults: dict | None = None) -> list[tuple[str, object, object]]:
    """``[(key, old value, new value), ...]`` for every leaf key that differs.

    A key the old record lacks whose new value is its default (``defaults``, flattened) is
    a key added by a later version with the earlier behaviour as its default: no change.
    A key the new config lacks that a later version removed, recorded with the behaviour
    the code kept (``config.RETIRED_KEYS``), is no change either."""
    from .config import RETIRED_KEYS
    a, b = _flatten(old), _flatten(new)
    defaults = defaults or {}
    out = []
    for k in sorted(set(a) | set(b)):
        if any(k == i or k.startswith(i + ".") for i in ignore):
            continue
        va, vb = a.get(k, "<absent>"), b.get(k, "<absent>")
        if k not in b and k in RETIRED_KEYS and RETIRED_KEYS[k] in (None, va):
            continue
        dk = k if k in defaults else ("cases.*." + k.split(".", 2)[2] if k.startswith("cases.") and k.count(".") == 2
                                      else k)
        if k not in a and dk in defaults and json.dumps(vb, default=str) == json.dumps(defaults[dk], default=str):
            continue
        if json.dumps(va, sort_keys=True, default=str) != json.dumps(vb, sort_keys=True, default=str):
            out.append((k, va, vb))
    return out


def _artefacts(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*.h5"))


def check_results_folder(config: dict, folder, config_name: str = "config.yaml") -> None:
    """Refuse a config whose settings differ from those recorded beside existing artefacts.

    ``config`` is the validated config with defaults filled in; the folder's record is
    ``folder/config.yaml``, written by the previous run. Nothing to protect (no record or
    no artefact) passes, and so does ``overwrite: true``."""
    if config.get(OVERWRITE_KEY):
        return
    folder = Path(folder)
    record = folder / config_name
    if not record.exists():
        return
    artefacts = _artefacts(folder)
    if not artefacts:
        return
    try:
        old = yaml.safe_load(record.read_text()) or {}
    except yaml.YAMLError:
        old = {}
    new = json.loads(json.dumps(config, default=str))
    diff = settings_differences(old, new, defaults=schema_defaults())
    if not diff:
        return
    shown = "; ".join(f"{k}: {a!r} -> {b!r}" for k, a, b in diff[:8])
    more = f" (and {len(diff) - 8} more)" if len(diff) > 8 else ""
    raise ConfigError(
        "profile", config.get("profile"),
        f"settings equal to those of the {len(artefacts)} artefacts already in {folder}/ "
        f"(recorded in {record}); these differ: {shown}{more}. Nothing was run. To keep that run, "
        f"give this profile another 'profile:' name; to replace it, rerun with "
        f"--config {OVERWRITE_KEY}=true")


def is_dry_run(argv) -> bool:
    """Whether the Snakemake command line asks for a dry run (``-n``, ``-np``,
    ``--dry-run``, ``--dryrun``); Snakemake sets its own flag only after parsing the
    Snakefile, too late for what the Snakefile writes while it loads."""
    for a in argv[1:]:
        if a in ("--dry-run", "--dryrun"):
            return True
        if a.startswith("-") and not a.startswith("--") and a[1:].isalpha() and "n" in a[1:]:
            return True
    return False
