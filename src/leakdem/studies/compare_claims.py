"""Two claims tables side by side: do the verdicts follow the packings?

Reads two ``claims.csv`` (e.g. the default's, on bed seeds 1-5, and the same profile on the
disjoint seeds 6-10) and writes, per horizon present in both and per prediction, the two
verdicts, whether they agree, and each table's n and intervals; the count of agreeing
predictions is the headline.

    leakdem claims-compare --table "seeds 1-5=results/default/claims.csv" \\
        --table "seeds 6-10=results/disjoint_seeds/claims.csv" --out results/claims_seeds.md
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
from pathlib import Path

from ..errors import ConfigError

__all__ = ["read_claims", "compare", "add_claims_compare_parser"]


def read_claims(path: Path) -> list[dict]:
    path = Path(path)
    if not path.exists():
        raise ConfigError("--table", str(path), "an existing claims.csv")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def compare(a: list[dict], b: list[dict], horizon: str = "calibrated") -> list[dict]:
    """Per prediction at ``horizon`` in both tables: the two verdicts and whether they agree
    (at 0.75x and 1.25x too)."""
    ka = {r["id"]: r for r in a if r["horizon"] == horizon and r["kind"] == "prediction"}
    kb = {r["id"]: r for r in b if r["horizon"] == horizon and r["kind"] == "prediction"}
    rows = []
    for cid in ka:
        if cid not in kb:
            continue
        ra, rb = ka[cid], kb[cid]
        rows.append({"id": cid, "claim": ra["claim"], "a": ra["verdict"], "b": rb["verdict"],
                     "agree": ra["verdict"] == rb["verdict"],
                     "agree_0.75x": ra.get("verdict_0.75x") == rb.get("verdict_0.75x"),
                     "agree_1.25x": ra.get("verdict_1.25x") == rb.get("verdict_1.25x"),
                     "n_a": ra.get("n", ""), "n_b": rb.get("n", ""), "t_a": ra.get("t_s", ""), "t_b": rb.get("t_s", ""),
                     "ci_a": ra.get("ci90", ""), "ci_b": rb.get("ci90", "")})
    return rows


def write_compare(labels, tables, out: Path, command: str) -> Path:
    from ..io import git_revision, host_cpu
    rows = compare(*tables)
    n_ok = sum(r["agree"] for r in rows)
    la, lb = labels
    lines = [f"# Verdicts on two disjoint ensembles: {la} and {lb}", "",
             f"- date: {datetime.date.today().isoformat()}", f"- revision: {git_revision()[:7]}",
             f"- machine: {os.cpu_count()} cores, {host_cpu()['cpu']}", f"- command: `{command}`", "",
             f"**{n_ok} of {len(rows)} predictions get the same verdict** at each ensemble's own calibrated "
             f"horizon ({sum(r['agree_0.75x'] for r in rows)} at 0.75x, {sum(r['agree_1.25x'] for r in rows)} at "
             "1.25x).", "",
             f"| id | claim | {la} | {lb} | same | t (s) | n | CI90 ({la}) | CI90 ({lb}) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t = f"{float(r['t_a']):.3g} / {float(r['t_b']):.3g}" if r["t_a"] and r["t_b"] else "-"
        cell = lambda s: str(s).replace("|", "\\|")
        lines.append(f"| {r['id']} | {cell(r['claim'])} | {r['a']} | {r['b']} | {'yes' if r['agree'] else 'no'} | {t} | "
                     f"{cell(r['n_a'])} / {cell(r['n_b'])} | {cell(r['ci_a'])} | {cell(r['ci_b'])} |")
    lines.append("")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    return out


def cmd_claims_compare(args) -> int:
    if len(args.table) != 2:
        raise ConfigError("--table", args.table, "exactly two LABEL=claims.csv")
    labels, tables = [], []
    for item in args.table:
        if "=" not in item:
            raise ConfigError("--table", item, "LABEL=PATH to a claims.csv")
        label, path = item.split("=", 1)
        labels.append(label.strip())
        tables.append(read_claims(Path(path.strip())))
    cmd = "leakdem claims-compare " + " ".join(f"--table '{x}'" for x in args.table) + f" --out {args.out}"
    print(write_compare(labels, tables, args.out, cmd))
    return 0


def add_claims_compare_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("claims-compare", help="two claims tables' verdicts side by side",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--table", action="append", required=True, help="LABEL=claims.csv, twice")
    p.add_argument("--out", type=Path, default=Path("results/claims_compare.md"), help="the Markdown table")
    p.set_defaults(func=cmd_claims_compare)
    return p
