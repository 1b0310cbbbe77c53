"""Progress bars (tqdm, the optional ``progress`` extra) for work that takes a while: a
single run, a batch, a Monte Carlo or sweep (``rotorlab.studies``), the frames of an
animation. One helper, :func:`progress_bar`, serves them all.

A bar is drawn on stderr, only when stderr is a terminal, only once the work has taken
:data:`DELAY` s (a short run shows nothing), and only when tqdm is installed. It is updated
between the compiled kernel's chunks of work, never from inside a kernel.
"""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator

DELAY = 1.0
"""Seconds of work before a bar appears."""


def wanted(progress: bool | None) -> bool:
    """Whether to draw a bar: ``progress`` if given, else whether stderr is a terminal;
    never without tqdm."""
    if progress is None:
        isatty = getattr(sys.stderr, "isatty", None)
        progress = bool(isatty and isatty())
    if not progress:
        return False
    try:
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


@contextlib.contextmanager
def progress_bar(total: int, desc: str, unit: str,
                 progress: bool | None = None) -> Iterator[Callable[[int], None] | None]:
    """A bar of ``total`` ``unit`` s (steps, vehicles, frames) labelled ``desc``; yields
    ``show(done)``, to be called with the amount done so far, or ``None`` when no bar is
    wanted (:func:`wanted`), so that the caller can skip the chunking a bar needs."""
    if not wanted(progress):
        yield None
        return
    from tqdm import tqdm

    from .errors import shorten

    # a scenario's name may be long or hold control characters: one short line
    bar = tqdm(total=total, desc=shorten(desc, 40), unit=unit, file=sys.stderr, delay=DELAY,
               leave=False, dynamic_ncols=True)

    def show(done: int) -> None:
        bar.update(max(0, min(done, total) - bar.n))

    try:
        yield show
    finally:
        bar.close()
