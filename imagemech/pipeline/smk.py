"""The adaptor between a Snakemake ``script:`` and a step function.

A wrapper in ``workflow/scripts/`` is two lines::

    from imagemech.pipeline.smk import call
    call(snakemake, "imagemech.pipeline.model:lattice_step")

:func:`call` passes the rule's *named* inputs, outputs and params (plus ``threads`` when the
function takes it) as keyword arguments, and sends logging, warnings, stdout and stderr to the
rule's log file, so a failed job's log says what went wrong.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import logging
import time
import traceback
from typing import Any, Callable


def resolve(target: str | Callable[..., Any]) -> Callable[..., Any]:
    if callable(target):
        return target
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


def keyword_arguments(smk: Any, func: Callable[..., Any]) -> dict[str, Any]:
    """Named input/output/params of ``smk`` (a Snakemake job object) that ``func`` accepts."""
    kwargs: dict[str, Any] = {}
    for section in (smk.input, smk.output, smk.params):
        for key, value in section.items():
            if key in kwargs:
                raise TypeError(f"rule {smk.rule}: '{key}' is named twice among input, output and params")
            kwargs[key] = value
    sig = inspect.signature(func)
    if "threads" in sig.parameters:
        kwargs["threads"] = smk.threads
    accepts_any = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
    unknown = [k for k in kwargs if k not in sig.parameters and not accepts_any]
    if unknown:
        raise TypeError(f"rule {smk.rule}: {func.__name__} takes no argument(s) {', '.join(unknown)}")
    return kwargs


@contextlib.contextmanager
def logging_to(path: str | None):
    """Logging (INFO), warnings, stdout and stderr into ``path`` for the duration."""
    if path is None:
        yield
        return
    with open(path, "w", encoding="utf-8") as fh:
        handler = logging.StreamHandler(fh)
        handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s: %(message)s"))
        root = logging.getLogger()
        old_level = root.level
        root.addHandler(handler)
        root.setLevel(logging.INFO)
        logging.captureWarnings(True)
        try:
            with contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
                yield
        finally:
            root.removeHandler(handler)
            root.setLevel(old_level)


def call(smk: Any, target: str | Callable[..., Any]) -> Any:
    """Run ``target`` (``"module:function"`` or a callable) for the Snakemake job ``smk``."""
    func = resolve(target)
    log = smk.log[0] if len(smk.log) else None
    with logging_to(log):
        start = time.perf_counter()
        logging.getLogger("imagemech.pipeline").info("rule %s: %s(%s)", smk.rule, func.__name__,
                                                     dict(smk.wildcards.items()))
        try:
            result = func(**keyword_arguments(smk, func))
        except Exception:
            traceback.print_exc()
            raise
        logging.getLogger("imagemech.pipeline").info("done in %.2f s", time.perf_counter() - start)
    return result
