"""``leakdem study``: run a study of the registry, list them, or collect their run outputs."""
from __future__ import annotations

import subprocess
from pathlib import Path


def add_study_parser(sub) -> None:
    from ..helpformat import HelpFormatter
    from .registry import STUDIES
    c = sub.add_parser(
        "study", help="run a study beside the reproduction (or list them, or collect their run outputs)",
        formatter_class=HelpFormatter,
        description="Every study beside the reproduction is one entry of leakdem.studies.STUDIES: what it reads, "
                    "its command (a Snakemake target or a leakdem command), the run outputs it writes and the "
                    "manual pages that show them. 'leakdem study NAME' runs its command from the repository root; "
                    "--list lists them; --collect copies every finished run output into docs/runs/ (make "
                    "docs-figures). Studies: " + ", ".join(STUDIES) + ".")
    c.add_argument("name", nargs="?", help="the study to run")
    c.add_argument("--list", action="store_true", help="list the studies, their commands and run outputs")
    c.add_argument("--collect", action="store_true",
                   help="copy every finished run output into docs/runs/ (those not made yet are listed)")
    c.add_argument("--provenance", action="store_true",
                   help="list every run output of docs/runs/ with the date, revision and machine it names")
    c.add_argument("--dry-run", action="store_true", help="print the study's command instead of running it")
    c.add_argument("--root", type=Path, default=Path("."), help="the repository root")
    c.set_defaults(func=cmd_study)


def cmd_study(args) -> int:
    from ..errors import ConfigError
    from .registry import STUDIES, collect, run_outputs, study
    if args.list:
        for s in STUDIES.values():
            print(f"{s.name}: {s.summary}\n  run: {s.command_text}\n  reads: {s.reads or '-'}\n"
                  f"  code: {s.code}\n  writes: {', '.join('docs/runs/' + o.name for o in s.outputs)}")
        return 0
    if args.provenance:
        from ..io import carried_provenance
        unnamed = 0
        for s, o in run_outputs():
            path = Path(args.root) / "docs" / "runs" / o.name
            if not path.is_file():
                print(f"{o.name}: not made yet (study {s.name})")
                continue
            own = carried_provenance(path)
            unnamed += not own.get("machine")
            print(f"{o.name}: study {s.name}; date {own.get('date', '-')}, revision {own.get('revision', '-')}, "
                  f"machine {own.get('machine', 'NOT NAMED')}")
        print(f"study --provenance: {unnamed} run outputs name no machine")
        return 0
    if args.collect:
        copied, missing = collect(args.root)
        print(f"study --collect: {len(copied)} run outputs copied, {len(missing)} not made yet")
        return 0 if copied else 2
    if not args.name:
        raise ConfigError("study", None, f"a study's name (one of {', '.join(STUDIES)}), --list or --collect")
    s = study(args.name)
    if args.dry_run:
        print(s.command_text)
        return 0
    return subprocess.run(list(s.command), cwd=args.root).returncode
