"""The project's one compiler setting: every kernel is compiled by numba with an on-disk
cache, so the compile cost is paid once per machine and version, not once per process.

numba invalidates a cached kernel only when the kernel's own file changes, not when a
function it calls from another file does. So the cache lives in a folder named after a hash
of all of rotorlab's sources (``$XDG_CACHE_HOME/rotorlab/numba-<hash>``, default
``~/.cache``): any change to any source gives a fresh cache, and a stale kernel is never
loaded. A ``NUMBA_CACHE_DIR`` set by the user is respected.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _source_hash() -> str:
    h = hashlib.sha256()
    root = Path(__file__).parent
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> str:
    """Where this version's compiled kernels are cached."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.environ["NUMBA_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "rotorlab", f"numba-{_source_hash()}")


numba.config.CACHE_DIR = cache_dir()

jit = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
"""Decorator for scalar kernels: no parallelism, no fast-math (results are bit-for-bit the
same whether a vehicle runs alone or in a batch), and no numba runtime (NRT). Without the
runtime a kernel cannot allocate arrays, and it does no reference counting of the arrays it
handles: with the runtime, the atomic increments and decrements of array reference counts
took a third of the closed loop's time (perf, one thread) and contended between threads.
Callers allocate (``jit_alloc``) and pass arrays in."""

jit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", _nrt=False,
                        inline="always")
"""``jit`` for small hot functions, inlined into each caller by numba (LLVM does not inline
across separately compiled functions), so no call overhead. Each call site compiles its own
copy, so keep it to a few hot leaves."""

jit_alloc = numba.njit(cache=True, nogil=True, error_model="numpy")
"""``jit`` with the numba runtime, for kernels that allocate arrays; keep them out of the
per-step path."""
