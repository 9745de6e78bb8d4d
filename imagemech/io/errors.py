"""One exception type for malformed files: its message is ``FILE:LINE: problem``."""

from __future__ import annotations

from pathlib import Path


class InputFormatError(ValueError):
    """Malformed input file; ``str(err)`` is ``FILE:LINE: problem`` (LINE 0 = whole file)."""

    def __init__(self, path: Path | str, line: int, problem: str) -> None:
        self.path = str(path)
        self.line = line
        self.problem = problem
        super().__init__(f"{self.path}:{line}: {problem}")
