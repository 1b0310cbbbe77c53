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

import llvmlite.binding

# Intel's SVML would give the lanes of a vectorised loop different sines than the scalar
# remainder lanes (glibc), and so a vehicle in a batch other results than alone; numba uses
# it only where it is installed (conda's icc_rt), and reads this switch at import
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

import numba  # noqa: E402

if numba.config.USING_SVML:         # numba was imported before rotorlab: switch SVML off
    numba.config.USING_SVML = False
    llvmlite.binding.set_option("rotorlab", "-vector-library=none")
# numba re-reads its settings from the environment at a compile when a NUMBA_ variable has
# changed since it last read them, as the switch above has if numba was imported first: read
# them now, so that it does not later drop the CACHE_DIR set below
numba.core.config.reload_config()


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

INLINE_THRESHOLD = 20_000
"""LLVM's inline threshold while rotorlab compiles (its default, 225, is far too small for a
control law or the plant's derivative). The per-step kernels are written as one function
per vehicle and lane (``layout.LANES``) called inside loops over the lanes; only when LLVM
inlines the whole callee into the loop can it vectorise the loop (several vehicles per SIMD
instruction) and fold the row offsets, which are compile-time constants at the call site.
numba's own inlining (``inline="always"``, at its IR level) does the same but did not
finish on the closed loop (more than 12 CPU minutes and 9.9 GB before it was stopped), so
rotorlab leaves inlining to LLVM. 20,000 inlines every control law into its lane loop; with
100,000 LLVM also inlined the whole closed loop into each batch driver: the first batch
compiled in 177 s instead of 116 s and ran no faster. The setting is process-wide: other
numba code compiled in the same process is inlined more eagerly too (faster or larger,
never different results)."""
llvmlite.binding.set_option("rotorlab", f"-inline-threshold={INLINE_THRESHOLD}")

jit_inline = jit
"""``jit`` for a function meant to be inlined into its callers by LLVM (see
``INLINE_THRESHOLD``): the per-lane kernels and the scalar helpers they call."""

jit_alloc = numba.njit(cache=True, nogil=True, error_model="numpy")
"""``jit`` with the numba runtime, for kernels that allocate arrays; keep them out of the
per-step path."""

