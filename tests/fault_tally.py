"""Counts for the faults table of docs/faults.md, reported by tests in any folder.

Each test reports what it tried through pytest's ``record_property("fault_tally", {...})``;
tests/faults/conftest.py sums the session's tallies per category into the table. Importable from
every test folder: pytest puts tests/ on sys.path for tests/conftest.py.
"""

from __future__ import annotations

from collections.abc import Callable

RecordProperty = Callable[[str, object], None]


def row(category: str, tried: str, cases: int, crashes: int = 0, data_lost: int = 0,
        skipped: str | None = None) -> dict[str, object]:
    """One row's worth of counts for the faults table (summed per category over the session)."""
    return {"category": category, "tried": tried, "cases": cases, "crashes": crashes, "data_lost": data_lost,
            "skipped": skipped}


def tally(record: RecordProperty, category: str, tried: str, cases: int, crashes: int = 0,
          data_lost: int = 0, skipped: str | None = None) -> None:
    """Report a :func:`row` for this test."""
    record("fault_tally", row(category, tried, cases, crashes, data_lost, skipped))


def run_counted(prop: Callable[[], None], record: RecordProperty, category: str, tried: str,
                examples: Callable[[], int]) -> None:
    """Run a hypothesis property and tally the examples it tried, also when it fails; an exception
    other than a failed assertion counts as a crash."""
    crashed = 0
    try:
        prop()
    except AssertionError:
        raise
    except Exception:
        crashed = 1
        raise
    finally:
        tally(record, category, tried, examples(), crashes=crashed)
