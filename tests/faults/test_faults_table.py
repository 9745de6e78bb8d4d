"""The faults table's bookkeeping: tallies summed per category, skipped rows, and the drift check
that keeps docs/faults.md equal to what the tests counted."""

from __future__ import annotations

from faults_table import BEGIN, END, drift, merge, render, replace_table


def tally(category: str, cases: int, skipped: str | None = None, lost: int = 0) -> dict[str, object]:
    return {"category": category, "tried": f"{category} cases", "cases": cases, "crashes": 0, "data_lost": lost,
            "skipped": skipped}


def doc_of(rows_text: str) -> str:
    return f"# Faults\n\n{BEGIN}\n{rows_text}{END}\n\nmore text\n"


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
