"""All-or-nothing output: files are staged as temporaries next to their targets and renamed
into place only when every one of them is complete (POSIX ``rename`` is atomic per file).

If anything fails before :meth:`StagedOutputs.commit`, every temporary is removed and no
target is touched, so a failed run never leaves a half-written data file behind.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from types import TracebackType
from typing import BinaryIO

from .errors import OutputError


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class StagedOutputs:
    """Context manager collecting temporary files; ``commit()`` renames them all."""

    def __init__(self, durable: bool = True) -> None:
        self._durable = durable
        self._staged: list[tuple[Path, Path, BinaryIO]] = []
        self._committed = False

    def open(self, target: str | os.PathLike[str]) -> BinaryIO:
        """Open a binary temporary for ``target`` (created in the target's folder)."""
        path = Path(target)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            os.fchmod(fd, 0o666 & ~_umask())
        except OSError as exc:
            raise OutputError(f"cannot create output: {exc.strerror}", path) from exc
        handle = os.fdopen(fd, "wb")
        self._staged.append((path, Path(tmp), handle))
        return handle

    def write_bytes(self, target: str | os.PathLike[str], data: bytes) -> None:
        handle = self.open(target)
        try:
            handle.write(data)
        except OSError as exc:
            raise OutputError(f"cannot write output: {exc.strerror}", target) from exc

    def commit(self) -> None:
        """Flush, optionally fsync, and rename every staged file onto its target."""
        try:
            for target, _tmp, handle in self._staged:
                handle.flush()
                if self._durable:
                    os.fsync(handle.fileno())
                handle.close()
        except OSError as exc:
            self.abort()
            raise OutputError(f"cannot write output: {exc.strerror}", target) from exc
        for target, tmp, _handle in self._staged:
            try:
                os.replace(tmp, target)
            except OSError as exc:
                self.abort()
                raise OutputError(f"cannot rename output into place: {exc.strerror}", target) from exc
        self._committed = True
        self._staged.clear()

    def abort(self) -> None:
        """Remove every staged temporary that was not renamed yet."""
        for _target, tmp, handle in self._staged:
            if not handle.closed:
                handle.close()
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
        self._staged.clear()

    def __enter__(self) -> "StagedOutputs":
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None or not self._committed:
            self.abort()
