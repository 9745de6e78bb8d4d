"""Errors of img2particle and the exit codes the command line maps them to.

Every error carries the *source* it concerns (an input file, the config file or the command
line) so that the one-line message names what to fix: ``SOURCE: problem``. Exit codes follow
the engine's table (culsm_src/README.md): 1 usage, 2 input error, 4 I/O error.
"""

from __future__ import annotations

import os

EXIT_OK = 0
EXIT_USAGE = 1
EXIT_INPUT = 2
EXIT_IO = 4


class Img2ParticleError(Exception):
    """Base class: an expected failure caused by the input, reported as one line."""

    exit_code: int = EXIT_INPUT

    def __init__(self, message: str, source: str | os.PathLike[str] | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.source = None if source is None else os.fspath(source)

    def with_source(self, source: str | os.PathLike[str]) -> "Img2ParticleError":
        """Return this error naming ``source`` unless it already names one."""
        if self.source is None:
            self.source = os.fspath(source)
        return self

    def __str__(self) -> str:
        return f"{self.source}: {self.message}" if self.source else self.message


class ImageError(Img2ParticleError):
    """An image that cannot be read or has no usable content."""


class ParameterError(Img2ParticleError):
    """A parameter outside its valid range or inconsistent with the input."""


class SegmentationError(Img2ParticleError):
    """The image cannot support the requested segmentation."""


class NotchError(Img2ParticleError):
    """A notch that does not fit the model or removes nothing."""


class ModelError(Img2ParticleError):
    """A model that cannot be built, e.g. no particles left."""


class OutputError(Img2ParticleError):
    """An output file that cannot be written."""

    exit_code = EXIT_IO
