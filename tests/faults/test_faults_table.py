"""The faults table's bookkeeping: a property's tally (crashes apart from failures), tallies summed
per category, skipped rows, and the drift check that keeps docs/faults.md equal to what the tests
counted."""

from __future__ import annotations

import pytest

from fault_tally import row, run_counted
from faults_table import BEGIN, END, drift, merge, render, replace_table


def tally(category: str, cases: int, skipped: str | None = None, lost: int = 0) -> dict[str, object]:
    return row(category, f"{category} cases", cases, data_lost=lost, skipped=skipped)


def doc_of(rows_text: str) -> str:
    return f"# Faults\n\n{BEGIN}\n{rows_text}{END}\n\nmore text\n"


def test_a_property_is_tallied_whether_it_passes_fails_or_crashes() -> None:
    recorded: list[tuple[str, object]] = []

    def record(name: str, value: object) -> None:
        recorded.append((name, value))

    def fail() -> None:
        raise AssertionError("a counterexample")

    def crash() -> None:
        raise KeyError("not an assertion")

    run_counted(lambda: None, record, "c", "t", lambda: 3)
    with pytest.raises(AssertionError):
        run_counted(fail, record, "c", "t", lambda: 2)
    with pytest.raises(KeyError):
        run_counted(crash, record, "c", "t", lambda: 1)
    assert recorded == [("fault_tally", row("c", "t", 3)), ("fault_tally", row("c", "t", 2)),
                        ("fault_tally", row("c", "t", 1, crashes=1))]


def test_tallies_of_a_category_are_summed_and_ordered() -> None:
    rows = merge([tally("memory", 2), tally("kill and resume", 3), tally("memory", 1, lost=1)])
    assert [(r.category, r.cases, r.data_lost) for r in rows] == [("kill and resume", 3, 0), ("memory", 3, 1)]


def test_a_category_that_ran_somewhere_is_not_skipped() -> None:
    (row,) = merge([tally("disk full (tmpfs)", 0, skipped="no mount namespace"), tally("disk full (tmpfs)", 4)])
    assert row.skipped is None and row.cases == 4
    (skipped,) = merge([tally("memory (GPU)", 0, skipped="no CUDA device")])
    assert "| skipped: no CUDA device | - | - |" in render([skipped])


def test_drift_finds_a_changed_count_and_ignores_partial_sessions() -> None:
    counted = [tally("kill and resume", 18), tally("memory", 3)]
    doc = doc_of(render(merge(counted)))
    assert drift(merge(counted), doc) == []
    assert len(drift(merge([tally("kill and resume", 17), tally("memory", 3)]), doc)) == 1
    assert drift(merge([tally("memory", 99)]), doc) == []  # kill and resume did not run: no verdict


def test_rows_skipped_on_either_side_compare_by_name() -> None:
    here = [tally("memory", 3), tally("memory (GPU)", 0, skipped="no CUDA device")]
    on_gpu = [tally("memory", 3), tally("memory (GPU)", 1)]
    assert drift(merge(on_gpu), doc_of(render(merge(here)))) == []
    assert drift(merge(here), doc_of(render(merge(on_gpu)))) == []


def test_replace_table_keeps_the_rest_of_the_doc() -> None:
    doc = doc_of("old table\n")
    new = replace_table(doc, "| new |\n")
    assert new == f"# Faults\n\n{BEGIN}\n| new |\n{END}\n\nmore text\n"
