"""The vectorised number formatting must equal Python's '%d' and '%.17g' exactly."""

from __future__ import annotations

import io

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from img2particle.textformat import ConstColumn, CountColumn, FloatColumn, UIntColumn, uint_chars, write_rows


def decode(chars: np.ndarray) -> list[str]:
    return [bytes(row).decode("ascii") for row in chars]


@given(st.lists(st.integers(min_value=0, max_value=10**12 - 1), min_size=1, max_size=50))
@settings(max_examples=200, deadline=None)
def test_uint_chars_equal_python(values: list[int]) -> None:
    width = len(str(max(values)))
    text = decode(uint_chars(np.array(values, dtype=np.int64), width))
    assert text == [str(v).rjust(width) for v in values]


def test_uint_chars_group_edges() -> None:
    values = np.array([0, 9, 10, 9999, 10000, 10001, 99999999, 100000000, 1000000000000 - 1])
    width = 12
    assert decode(uint_chars(values, width)) == [str(v).rjust(width) for v in values.tolist()]


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1, max_size=50))
@settings(max_examples=200, deadline=None)
def test_float_column_is_exact_17g(values: list[float]) -> None:
    column = FloatColumn(np.array(values))
    text = [t.strip() for t in decode(column.chars(0, len(values)))]
    assert text == ["%.17g" % (v + 0.0) for v in values]
    assert [float(t) for t in text] == values  # round trip


def test_write_rows_tokens() -> None:
    ids = CountColumn(1, 5)
    kinds = UIntColumn(np.array([0, 1, 2, 3, 12]), offset=1)
    xs = FloatColumn(np.array([0.1, -2.5, 1e-300, 3.0, 0.1]))
    buf = io.BytesIO()
    written = write_rows(buf, [ids, kinds, xs, ConstColumn(b"0")], 5, chunk=2)
    lines = buf.getvalue().decode().splitlines()
    assert written == len(buf.getvalue())
    assert [line.split() for line in lines] == [
        ["1", "1", "%.17g" % 0.1, "0"],
        ["2", "2", "-2.5", "0"],
        ["3", "3", "%.17g" % 1e-300, "0"],
        ["4", "4", "3", "0"],
        ["5", "13", "%.17g" % 0.1, "0"],
    ]
