"""Screenshots of the built manual at 1280 px, and every page's height (for the issue that
asks for them and for a reader checking a page's length).

    python docs/tools/screenshots.py docs/_build/html --out docs/screenshots

Writes ``<page>.png`` (the first screen, 1280 x 900) of the front page, the reproduction
page, the configuration reference and the speed page, and ``heights.csv`` (every page's
full height in px at 1280 px). Needs Chromium and playwright, as the browser test does.
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests" / "docs"))
from test_browser import WIDTH, _playwright_chromium, chromium  # noqa: E402

SHOTS = ("index", "reproduction", "configuration", "speed")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("html", type=Path, help="the built manual (make docs: docs/_build/html)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--full", action="store_true", help="whole pages instead of their first screen")
    args = ap.parse_args(argv)
    args.html = args.html.resolve()
    exe = chromium() or _playwright_chromium()
    if exe is None:
        print("no Chromium: apt-get install chromium, or set LEAKDEM_CHROMIUM", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright
    args.out.mkdir(parents=True, exist_ok=True)
    import datetime
    import os
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))
    from leakdem.io import git_revision, host_cpu
    stamp = {"date": datetime.date.today().isoformat(), "revision": git_revision()[:7],
             "machine": f"{os.cpu_count()} cores, {host_cpu()['cpu']}",
             "command": "python docs/tools/screenshots.py " + " ".join(sys.argv[1:] if argv is None else argv)}
    rows = []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        page = b.new_page(viewport={"width": WIDTH, "height": 900})
        for f in sorted(args.html.rglob("*.html")):
            if "_static" in f.parts or f.name in ("genindex.html", "search.html"):
                continue
            page.goto(f.as_uri(), wait_until="load")
            page.wait_for_timeout(150)
            rel = f.relative_to(args.html).with_suffix("").as_posix()
            rows.append({"page": rel, "height_px": page.evaluate("document.documentElement.scrollHeight"), **stamp})
            if rel in SHOTS:
                page.screenshot(path=str(args.out / f"{rel}.png"), full_page=args.full)
        b.close()
    with open(args.out / "heights.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["page", "height_px", "date", "revision", "machine", "command"])
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        if r["page"] in SHOTS:
            print(f"{r['page']}: {r['height_px']} px")
    return 0


if __name__ == "__main__":
    sys.exit(main())
