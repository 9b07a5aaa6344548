"""Ingest every real third-party file that a built-in plugin reads, and report the counts.

Runs ``Catalog.ingest`` (validation, rejected rows kept aside, provenance) into a
temporary catalog on every file of the shared reference data (``../shared/data`` next
to the repository, ``$ROTORBASE_SHARED_DATA``, or ``--shared DIR``) that an installed
built-in plugin claims, and prints one row per file and kind: accepted rows, rejected
rows and the main rejection reasons (the top three rules, with the number of rows each
rejected). The hundreds of small per-propeller files under ``Props/`` are summed into
one row per file type. This is the table quoted in the README::

    python benchmarks/ingest_report.py --markdown
    python benchmarks/ingest_report.py --shared /path/to/data --plugin drivecalc

Not a test: it reads files that the repository does not ship.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
import warnings
from collections import Counter, defaultdict
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parents[1]
#: Plugins shipped with rotorbase that read third-party formats.
BUILTIN = ("fastuav", "drivecalc", "motocalc", "apc", "uiuc", "csv")
#: Folders of plain CSV exports of the binary databases (not a vendor format).
EXPORT_DIRS = ("derived_csv",)


def shared_dir(arg: str | None) -> Path:
    for cand in (arg, os.environ.get("ROTORBASE_SHARED_DATA"), REPO.parent / "shared" / "data"):
        if cand and Path(cand).is_dir():
            return Path(cand)
    raise SystemExit("shared reference data not found: pass --shared DIR or set ROTORBASE_SHARED_DATA")


def group_of(rel: str) -> str:
    """Files of the per-propeller folders are summed by type; the others stand alone."""
    m = re.match(r"^(.*/Props)/[^/]+/(.+)$", rel)
    if not m:
        return rel
    name = m.group(2)
    if name.startswith("PER3_"):
        pattern = "PER3_*.dat"
    elif name.endswith("_geom.txt"):
        pattern = "*_geom.txt"
    elif "_static_" in name:
        pattern = "*_static_*.txt"
    else:
        pattern = "*_<rpm>.txt"
    return f"{m.group(1)}/*/{pattern}"


def candidate_files(root: Path, plugins: tuple[str, ...]) -> list[tuple[Path, str]]:
    """(file, plugin name) for every file a selected built-in plugin claims."""
    from rotorbase.plugins import registry

    found = registry.plugins()
    chosen = [found[n].plugin for n in plugins if n in found]
    out = []
    for path in sorted(root.rglob("*")):
        if not path.is_file() or any(part in EXPORT_DIRS or part.startswith(".") for part in path.parts):
            continue
        for plugin in chosen:
            try:
                if plugin.sniff(path):
                    out.append((path, plugin.name))
                    break
            except Exception:  # a plugin's sniff must not stop the walk
                continue
    return out


def run(root: Path, plugins: tuple[str, ...]) -> tuple[pd.DataFrame, list[str], float]:
    from rotorbase.catalog import Catalog

    files = candidate_files(root, plugins)
    rows = []
    errors = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="rotorbase-ingest-report-") as tmp:
        cat = Catalog.open(Path(tmp) / "catalog", include_bundled=False)
        by_plugin = defaultdict(list)
        for path, name in files:
            by_plugin[name].append(path)
        for name, paths in by_plugin.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # duplicates etc. are in the report itself
                report = cat.ingest(paths, plugin=name)
            for fr in report.files:
                rel = Path(fr.path).relative_to(root).as_posix()
                if fr.status != "ingested":
                    errors.append(f"{rel}: {fr.status}: {fr.error}")
                    continue
                for k in fr.kinds.values():
                    rows.append({"group": group_of(rel), "plugin": fr.plugin, "kind": k.kind,
                                 "accepted": k.accepted, "rejected": k.rejected,
                                 "reasons": {f"{r.rule} ({r.column})": r.rows for r in k.reasons}, "files": 1})
    seconds = time.perf_counter() - t0
    if not rows:
        return pd.DataFrame(columns=["file", "plugin", "kind", "accepted", "rejected", "main rejection reasons"]), errors, seconds
    df = pd.DataFrame(rows)
    table = []
    for (group, plugin, kind), part in df.groupby(["group", "plugin", "kind"], sort=True):
        reasons = Counter()
        for r in part["reasons"]:
            reasons.update(r)
        top = ", ".join(f"{rule} {n:,}" for rule, n in reasons.most_common(3))
        n_files = int(part["files"].sum())
        label = group if n_files == 1 else f"{group} ({n_files} files)"
        table.append({"file": label, "plugin": plugin, "kind": kind, "accepted": int(part["accepted"].sum()),
                      "rejected": int(part["rejected"].sum()), "main rejection reasons": top})
    return pd.DataFrame(table), errors, seconds


def markdown(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---:" if c in ("accepted", "rejected") else "---"
                                                          for c in cols) + "|"]
    for rec in df.itertuples(index=False):
        cells = [f"{v:,}" if isinstance(v, int) else str(v).replace("|", "\\|") for v in rec]
        cells[0] = f"`{cells[0]}`"
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shared", help="the shared reference data directory (default: ../shared/data)")
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table (for the README)")
    ap.add_argument("--plugin", action="append", choices=BUILTIN,
                    help="only files of this plugin (repeatable; default: every built-in plugin)")
    args = ap.parse_args(argv)
    root = shared_dir(args.shared)
    table, errors, seconds = run(root, tuple(args.plugin or BUILTIN))
    if args.markdown:
        print(markdown(table))
    else:
        with pd.option_context("display.max_rows", None, "display.max_colwidth", 90, "display.width", 250):
            print(table.to_string(index=False))
    total_a, total_r = int(table["accepted"].sum()), int(table["rejected"].sum())
    print(f"\n{len(table)} rows; {total_a:,} rows accepted, {total_r:,} rejected; ingest took {seconds:.1f} s",
          file=sys.stderr)
    for e in errors:
        print("not ingested: " + e, file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
