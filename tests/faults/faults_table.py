"""The faults table of docs/faults.md, made from what the tests counted.

Tests report ``fault_tally`` properties (fault_tally.tally); at the end of a pytest session
tests/faults/conftest.py writes them to the ledger (``build/faults-ledger.json``, or
``$IMAGEMECH_FAULTS_LEDGER``) and fails the session when a complete run's counts differ from the
table in docs/faults.md. To refresh the table after changing a test::

    .venv/bin/pytest tests && .venv/bin/python tests/faults/faults_table.py --write
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "faults.md"
BEGIN, END = "<!-- faults-table:begin -->", "<!-- faults-table:end -->"
# Row order of the table; categories not listed follow in name order.
ORDER = ("kill and resume", "killed workflow", "disk full", "disk full (tmpfs)", "unwritable path", "memory",
         "memory (GPU)", "concurrent writers", "workflow lock", "fuzz corpus", "property: img2particle",
         "property: config schema")


def ledger_path() -> Path:
    env = os.environ.get("IMAGEMECH_FAULTS_LEDGER")
    return Path(env) if env else REPO / "build" / "faults-ledger.json"


@dataclass
class Row:
    category: str
    tried: list[str]
    cases: int = 0
    crashes: int = 0
    data_lost: int = 0
    skipped: str | None = None  # set when every tally of the category was skipped


def merge(tallies: Iterable[Mapping[str, object]]) -> list[Row]:
    rows: dict[str, Row] = {}
    ran: set[str] = set()
    for t in tallies:
        cat = str(t["category"])
        row = rows.setdefault(cat, Row(cat, []))
        if str(t["tried"]) not in row.tried:
            row.tried.append(str(t["tried"]))
        if t.get("skipped"):
            row.skipped = row.skipped or str(t["skipped"])
            continue
        ran.add(cat)
        row.cases += int(t["cases"])  # type: ignore[call-overload]
        row.crashes += int(t["crashes"])  # type: ignore[call-overload]
        row.data_lost += int(t["data_lost"])  # type: ignore[call-overload]
    for cat in ran:
        rows[cat].skipped = None
    rank = {c: k for k, c in enumerate(ORDER)}
    return sorted(rows.values(), key=lambda r: (rank.get(r.category, len(ORDER)), r.category))


def render(rows: Iterable[Row]) -> str:
    out = ["| category | what the tests try | cases | crashes | data lost |", "|---|---|---:|---:|---:|"]
    for r in rows:
        cases = f"skipped: {r.skipped}" if r.skipped else str(r.cases)
        crashes, lost = ("-", "-") if r.skipped else (str(r.crashes), str(r.data_lost))
        out.append(f"| {r.category} | {'; '.join(r.tried)} | {cases} | {crashes} | {lost} |")
    return "\n".join(out) + "\n"


def doc_rows(doc: str) -> dict[str, str]:
    """The table lines of the doc by category."""
    body = doc.split(BEGIN, 1)[1].split(END, 1)[0] if BEGIN in doc else ""
    lines = [ln for ln in body.strip().splitlines()[2:] if ln.startswith("| ")]
    return {ln.split(" | ", 1)[0][2:]: ln for ln in lines}


def drift(rows: list[Row], doc: str) -> list[str]:
    """Differences between the counted rows and the doc's table; [] when they agree or when this
    session did not run every category the doc lists (a partial run proves nothing). Rows that
    were skipped on either side (no GPU, no mount namespace) are compared by name only."""
    documented = doc_rows(doc)
    counted = {r.category: r for r in rows}
    if not documented or not set(documented) <= set(counted):
        return []
    problems = []
    for line in render(rows).splitlines()[2:]:
        cat = line.split(" | ", 1)[0][2:]
        if cat not in documented:
            if not counted[cat].skipped:
                problems.append(f"not in the doc: {line}")
        elif line != documented[cat] and not counted[cat].skipped and "| skipped: " not in documented[cat]:
            problems.append(f"doc:     {documented[cat]}\ncounted: {line}")
    return problems


def write_ledger(path: Path, tallies: list[Mapping[str, object]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"tallies": tallies, "rows": [asdict(r) for r in merge(tallies)]}, indent=1) + "\n",
                    encoding="utf-8")


def replace_table(doc: str, table: str) -> str:
    head, rest = doc.split(BEGIN, 1)
    return head + BEGIN + "\n" + table + END + rest.split(END, 1)[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ledger", type=Path, default=ledger_path())
    ap.add_argument("--write", action="store_true", help=f"rewrite the table in {DOC.relative_to(REPO)}")
    args = ap.parse_args(argv)
    rows = merge(json.loads(args.ledger.read_text(encoding="utf-8"))["tallies"])
    doc = DOC.read_text(encoding="utf-8")
    if args.write:
        DOC.write_text(replace_table(doc, render(rows)), encoding="utf-8")
        return 0
    if not set(doc_rows(doc)) <= {r.category for r in rows}:
        print(f"{args.ledger}: a partial session (not every category of the doc ran): nothing to compare")
        return 0
    problems = drift(rows, doc)
    print("\n".join(problems) if problems else f"{DOC.name} agrees with {args.ledger}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
