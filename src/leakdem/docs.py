"""The manual's configuration table, generated from the schema and the default profile,
and the schema's agreement with the package.

The ranges and names a key allows have one source, the package (``leakdem.config.LIMITS``
and ``CHOICES``, which the dataclasses check); the schema
(``workflow/schemas/config.schema.yaml``) carries the same ``minimum`` / ``maximum`` /
``enum`` keywords, with every key's description and default, and ``schema_mismatches``
lists where the two disagree. ``config/config.yaml`` gives the default profile's values.
The manual's configuration reference (``docs/manual/configuration.md``) holds no copy of
the table: its ``{config-table}`` directive puts ``config_table()`` into the page when the
manual is built, so the page follows the schema without a regeneration step.
``python -m leakdem.docs`` prints the table (``--out FILE`` writes it) after checking that
the schema agrees with the package; ``python -m leakdem.docs --check`` writes nothing and
exits 1 when the schema disagrees with the package or the manual page lacks the directive
(the test suite checks the same).
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import yaml

__all__ = ["config_rows", "config_table", "page_with_table", "schema_mismatches", "range_text", "BEGIN",
           "END", "PAGE", "DIRECTIVE", "main"]

BEGIN = "<!-- config-table: generated from the schema and config/config.yaml (leakdem.docs); do not edit -->"
END = "<!-- config-table: end -->"

SCHEMA = Path("workflow/schemas/config.schema.yaml")
PROFILE = Path("config/config.yaml")
PAGE = Path("docs/manual/configuration.md")
DIRECTIVE = "```{config-table}"


def _value(v) -> str:
    """A config value as the table shows it (YAML spelling, floats without noise)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return format(v, "g")
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        if all(isinstance(x, dict) and set(x) == {"defect_width", "gwl"} for x in v.values()):
            # the cases: name: opening (m, paper scale) / water level (m)
            return "; ".join(f"{k}: W {_value(x['defect_width'])}, GWL {_value(x['gwl'])}" for k, x in v.items())
        return "{" + ", ".join(f"{k}: {_value(x)}" for k, x in v.items()) + "}"
    if v is None:
        return "null"
    if isinstance(v, str):
        if v == "":
            return "''"
        return "(text)" if len(v) > 30 else v
    return str(v)


def _leaves(schema: dict):
    """``(key, schema node)`` for every documented key: one level into the sections, the
    cases table and the top-level scalars as one key each."""
    for section, node in schema["properties"].items():
        props = node.get("properties") if section != "cases" else None
        if props:
            for k, sub in props.items():
                yield f"{section}.{k}", sub
        else:
            yield section, node


RANGE_KEYWORDS = ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum")


def range_text(node: dict) -> str:
    """A schema node's range in words: ``> 0``, ``>= 1``, ``in (0, 1]``; '' without one."""
    lo = [(k, node[k]) for k in ("minimum", "exclusiveMinimum") if k in node]
    hi = [(k, node[k]) for k in ("maximum", "exclusiveMaximum") if k in node]
    if lo and hi:
        (kl, vl), (kh, vh) = lo[0], hi[0]
        return (f"in {'(' if kl.startswith('exclusive') else '['}{_value(vl)}, {_value(vh)}"
                f"{')' if kh.startswith('exclusive') else ']'}")
    if lo:
        k, v = lo[0]
        return f"{'>' if k.startswith('exclusive') else '>='} {_value(v)}"
    if hi:
        k, v = hi[0]
        return f"{'<' if k.startswith('exclusive') else '<='} {_value(v)}"
    return ""


def schema_mismatches(schema: dict) -> list[str]:
    """Where the schema's ranges and names differ from the package's (``LIMITS``,
    ``CHOICES``): one line per disagreement, empty when they agree. A scalar key with a
    range in the schema but none in the package is a disagreement too."""
    from .config import CHOICES, LIMITS
    out = []
    for key, node in _leaves(schema):
        if "." not in key or node.get("type") not in ("number", "integer", "string"):
            continue
        have = {k: float(node[k]) for k in RANGE_KEYWORDS if k in node}
        lim = LIMITS.get(key)
        want = {k: float(v) for k, v in lim.schema().items()} if lim else {}
        if have != want:
            out.append(f"{key}: schema range {have or 'none'}, package {want or 'none'}")
        enum = node.get("enum")
        if key in CHOICES and sorted(enum or ()) != sorted(CHOICES[key]):
            out.append(f"{key}: schema enum {enum}, package {list(CHOICES[key])}")
    # A case's own keys with a range in LIMITS (cases.<key>) against the schema's.
    case_props = _case_properties(schema)
    for k, node in case_props.items():
        if f"cases.{k}" not in LIMITS:
            continue
        have = {kw: float(node[kw]) for kw in RANGE_KEYWORDS if kw in node}
        lim = LIMITS.get(f"cases.{k}")
        want = {kw: float(v) for kw, v in lim.schema().items()} if lim else {}
        if have != want:
            out.append(f"cases.<name>.{k}: schema range {have or 'none'}, package {want or 'none'}")
    for key in LIMITS.keys() | CHOICES.keys():
        section, name = key.split(".")
        props = case_props if section == "cases" else schema["properties"].get(section, {}).get("properties", {})
        if name not in props:
            out.append(f"{key}: in the package, not in the schema")
    return out


def _case_properties(schema: dict) -> dict:
    return schema["properties"].get("cases", {}).get("additionalProperties", {}).get("properties", {})


def _get(cfg: dict, key: str):
    node = cfg
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def config_rows(schema: dict, profile: dict) -> list[dict]:
    """One row per key: ``key``, ``schema`` (the schema default), ``profile`` (the default
    profile's effective value: its own, else the schema default), ``allowed`` (the enum,
    or None), ``range`` (the allowed range in words, or '') and ``meaning`` (the schema's
    description)."""
    rows = []
    for key, node in _leaves(schema):
        default = node.get("default")
        try:
            value = _get(profile, key)
        except KeyError:
            value = default
        rows.append({"key": key, "schema": default, "profile": value, "allowed": node.get("enum"),
                     "range": range_text(node), "meaning": " ".join(str(node.get("description", "")).split())})
    return rows


def config_table(root=".") -> str:
    """The Markdown table (with its markers) for the repository at ``root``."""
    root = Path(root)
    schema = yaml.safe_load((root / SCHEMA).read_text())
    profile = yaml.safe_load((root / PROFILE).read_text()) or {}
    lines = [BEGIN]
    section = None
    # One table per section, under a line that can be linked to (#config-<section>); every
    # key its own anchor (#config-<section>-<key>), so a page or a message can point at it.
    for r in config_rows(schema, profile):
        top = r["key"].split(".")[0]
        if top != section:
            section = top
            what = " ".join(str(schema["properties"].get(top, {}).get("description", "")).split())
            lines += ["", f"(config-{anchor(top)})=", f"**`{top}`**" + (f": {what}" if what else ""), "",
                      "| key | schema default | `config/config.yaml` | meaning |", "|---|---|---|---|"]
        s, p = _value(r["schema"]), _value(r["profile"])
        same = r["schema"] == r["profile"]
        meaning = r["meaning"].replace("|", "\\|")
        if r["allowed"]:
            meaning += "; one of " + ", ".join(f"`{a}`" for a in r["allowed"])
        if r["range"]:
            meaning += f"; allowed {r['range']}"
        lines.append(f"| `{r['key']}` | {s} | {p if same else f'**{p}**'} | {meaning}"
                     f'<a id="config-{anchor(r["key"])}"></a> |')
    lines += ["", END]
    return "\n".join(lines)


def anchor(key: str) -> str:
    """The HTML id part of a configuration key (``seepage.n_min`` -> ``seepage-n-min``)."""
    return re.sub(r"[^a-z0-9]+", "-", key.lower()).strip("-")


def page_with_table(page: str, table: str) -> str:
    """``page`` with the text between the markers replaced by ``table``."""
    try:
        a = page.index(BEGIN)
        b = page.index(END, a) + len(END)
    except ValueError:
        raise ValueError(f"no config-table markers ({BEGIN!r} ... {END!r})") from None
    return page[:a] + table + page[b:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m leakdem.docs",
        description="Print the configuration table of the manual (docs/manual/configuration.md, where the "
                    "build puts it) from the schema (workflow/schemas/config.schema.yaml) and the default "
                    "profile (config/config.yaml), after checking the schema against the package.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--root", type=Path, default=Path("."), help="repository root")
    ap.add_argument("--out", type=Path, help="write the table to this file instead of printing it")
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 if the schema's ranges and names disagree with the package's "
                         f"or {PAGE} does not build the table")
    args = ap.parse_args(argv)
    mismatches = schema_mismatches(yaml.safe_load((args.root / SCHEMA).read_text()))
    if mismatches:
        print(f"{args.root / SCHEMA} disagrees with the package (leakdem.config LIMITS / CHOICES):\n  "
              + "\n  ".join(mismatches), file=sys.stderr)
        return 1
    table = config_table(args.root)
    if args.check:
        page = args.root / PAGE
        if not page.is_file() or DIRECTIVE not in page.read_text():
            print(f"{page}: the configuration reference does not build the table (no {DIRECTIVE} directive)",
                  file=sys.stderr)
            return 1
        return 0
    if args.out:
        args.out.write_text(table + "\n")
        print(f"{args.out}: configuration table written", file=sys.stderr)
    else:
        print(table)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
