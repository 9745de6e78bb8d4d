"""Fast, exact text formatting of numeric columns (fixed-width rows of bytes).

Writing 10 million particles and 30 million springs with Python's ``%`` costs tens of seconds;
numpy has no vectorised number-to-text conversion. Here integers are rendered through a table of
all 4-digit groups (one gather per group) and floating-point columns through their *distinct*
values, each formatted once with ``%.17g`` (round-trip exact), then gathered. A lattice has few
distinct coordinates per axis, so this is fast; any array is still formatted correctly.

Columns are right-aligned to a fixed width and separated by one space; readers that split on
white space (LAMMPS, ASE, OVITO, culsm) see exactly ``'%d' % v`` and ``'%.17g' % x``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import BinaryIO, Protocol, Sequence

import numpy as np

FLOAT_FORMAT = "%.17g"


def _group_tables() -> np.ndarray:
    """uint32 words of 4 ASCII chars: [0, 1e4) zero-padded, then blank-padded (0 -> 4 blanks),
    then blank-padded with 0 -> '   0'."""
    numbers = np.arange(10000)
    digits = np.stack([(numbers // 10**p) % 10 for p in (3, 2, 1, 0)], axis=1).astype(np.uint8) + ord("0")
    zero = digits.copy()
    blank = digits.copy()
    for col in range(3):  # leading zeros -> blanks
        blank[:, col] = np.where(numbers < 10 ** (3 - col), ord(" "), blank[:, col])
    blank_zero = blank.copy()
    blank[0, 3] = ord(" ")
    return np.ascontiguousarray(np.concatenate([zero, blank, blank_zero])).view(np.uint32).ravel()


_GROUPS = _group_tables()
_ZERO, _BLANK, _BLANK_ZERO = 0, 10000, 20000


def uint_width(max_value: int) -> int:
    return max(1, len(str(int(max_value))))


def uint_chars(values: np.ndarray, width: int) -> np.ndarray:
    """(n, width) uint8: non-negative integers right-aligned in ``width`` characters."""
    v = np.asarray(values, dtype=np.int64)
    if v.size and (v.min() < 0 or v.max() >= 10**width):
        raise ValueError(f"integers must be in [0, 1e{width}) for width {width}")
    groups = -(-width // 4)
    words = np.empty((v.size, groups), dtype=np.uint32)
    rest = v
    for g in range(groups - 1, -1, -1):  # least significant group is the last column
        power = 10 ** (4 * (groups - g))
        higher = v >= power  # any digit above this group
        if g == groups - 1:
            table = np.where(higher, _ZERO, _BLANK_ZERO)
        else:
            table = np.where(higher, _ZERO, _BLANK)
        words[:, g] = _GROUPS[table + rest % 10000]
        rest = rest // 10000
    chars = words.view(np.uint8).reshape(v.size, 4 * groups)
    return chars[:, 4 * groups - width :]


class Column(Protocol):
    width: int

    def chars(self, start: int, stop: int) -> np.ndarray:
        """(stop - start, width) uint8 for rows start..stop-1."""
        ...


@dataclass
class UIntColumn:
    """Non-negative integers ``values + offset`` (the offset turns 0-based indices into ids)."""

    values: np.ndarray
    offset: int = 0

    def __post_init__(self) -> None:
        self.width = uint_width(int(self.values.max()) + self.offset if self.values.size else 0)

    def chars(self, start: int, stop: int) -> np.ndarray:
        return uint_chars(self.values[start:stop].astype(np.int64) + self.offset, self.width)


@dataclass
class CountColumn:
    """Row numbers ``first, first + 1, ...`` (ids), generated chunk by chunk."""

    first: int
    n_rows: int

    def __post_init__(self) -> None:
        self.width = uint_width(self.first + max(self.n_rows - 1, 0))

    def chars(self, start: int, stop: int) -> np.ndarray:
        return uint_chars(np.arange(self.first + start, self.first + stop, dtype=np.int64), self.width)


@dataclass
class FloatColumn:
    """Floating-point values written with ``%.17g``, formatted once per distinct value."""

    values: np.ndarray

    def __post_init__(self) -> None:
        # + 0.0 turns -0.0 into 0.0, which np.unique would not tell apart
        distinct, inverse = np.unique(np.asarray(self.values, dtype=np.float64) + 0.0, return_inverse=True)
        self._inverse = inverse.astype(np.int32) if distinct.size < 2**31 else inverse
        text = [(FLOAT_FORMAT % x).encode("ascii") for x in distinct.tolist()]
        self.width = max((len(t) for t in text), default=1)
        self._table = np.frombuffer(b"".join(t.rjust(self.width) for t in text), dtype=np.uint8).reshape(-1, self.width)

    def chars(self, start: int, stop: int) -> np.ndarray:
        return self._table[self._inverse[start:stop]]


@dataclass
class ConstColumn:
    """The same text on every row."""

    text: bytes

    def __post_init__(self) -> None:
        self.width = len(self.text)
        self._row = np.frombuffer(self.text, dtype=np.uint8)

    def chars(self, start: int, stop: int) -> np.ndarray:
        return np.broadcast_to(self._row, (stop - start, self.width))


def write_rows(out: BinaryIO, columns: Sequence[Column], n_rows: int, chunk: int = 1 << 19) -> int:
    """Write ``n_rows`` lines of space-separated columns; returns bytes written."""
    widths = [c.width for c in columns]
    line = sum(widths) + len(widths)  # separators and newline
    offsets = np.cumsum([0] + [w + 1 for w in widths[:-1]])
    written = 0
    for start in range(0, n_rows, chunk):
        stop = min(n_rows, start + chunk)
        buf = np.full((stop - start, line), ord(" "), dtype=np.uint8)
        for column, offset, width in zip(columns, offsets, widths):
            buf[:, offset : offset + width] = column.chars(start, stop)
        buf[:, -1] = ord("\n")
        out.write(memoryview(buf).cast("B"))
        written += buf.size
    return written
