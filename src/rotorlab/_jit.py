"""The project's one compiler setting: every kernel is compiled by numba with an on-disk
cache, so the compile cost is paid once per machine, not once per process."""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, nogil=True, error_model="numpy")
"""Decorator for scalar kernels (no parallelism, no fast-math: results are bit-for-bit
the same whether a vehicle runs alone or in a batch)."""
