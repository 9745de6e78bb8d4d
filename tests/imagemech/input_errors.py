"""The readers' error contract, checked the same way for every reader: one line ``FILE:LINE: problem``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from imagemech.io import InputFormatError


def assert_input_error(read: Callable[[Path], object], path: Path, text: str, line: int, problem: str) -> None:
    """``read`` of a file holding ``text`` raises InputFormatError naming ``path:line`` and ``problem``."""
    path.write_text(text)
    with pytest.raises(InputFormatError) as err:
        read(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}:{line}: ") and problem in msg and "\n" not in msg, msg
