"""How the compiled closed loop reaches the plug-ins it was not written for.

The closed loop calls three functions: ``control_step``, ``reference_step`` and
``disturbance_step``. Each takes a *kernel key* (``kernel_key()``), a string that names
every registered controller, reference and disturbance. numba types the key as a literal
string, so the loop is compiled once per key, and each function's implementation is
generated at compile time from the plug-ins the key names (``numba.extending.overload``):
a chain of ``if code == i`` over the controllers (the kind is chosen per run by its
registration index), the same over the references, and every disturbance in turn. The
members' compiled functions are compile-time constants there, so LLVM inlines them into the
loop and its lane loops still vectorise.

Because the key is part of the compiled loop's signature, registering a plug-in gives a
new key, and the on-disk cache never hands back a loop compiled for another set of
plug-ins (a plug-in outside the package is named with a hash of its source file, so editing
it gives a new key too).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numba import types
from numba.extending import overload

from .. import control, disturbances, references  # noqa: F401  (registers the built-ins)
from .. import layout as L
from .._jit import compile_notice
from ..control.base import CONTROLLERS, ControllerSpec
from ..control.constrained import allocation_pass
from ..disturbances.base import DISTURBANCES, DisturbanceSpec
from ..group import G_DP, G_DS, G_EXT, at
from ..references.base import REFERENCES, ReferenceSpec

_OPTIONS = dict(nogil=True, error_model="numpy", _nrt=False)
_closure = numba.njit(**_OPTIONS)   # generated glue: compiled into its (cached) caller

_SNAPSHOTS: dict[str, tuple[tuple[ControllerSpec, ...], tuple[ReferenceSpec, ...],
                            tuple[DisturbanceSpec, ...]]] = {}


def kernel_key() -> str:
    """The key of the registered plug-ins, to pass to the compiled loop."""
    key = (f"controllers={CONTROLLERS.signature()};references={REFERENCES.signature()};"
           f"disturbances={DISTURBANCES.signature()}")
    _SNAPSHOTS[key] = (tuple(CONTROLLERS), tuple(REFERENCES), tuple(DISTURBANCES))
    return key


_ENTRIES: dict[tuple[int, str], Any] = {}


def call_keyed(kernel: Any, key: str, *args: Any, also: tuple[Any, ...] = ()) -> Any:
    """``kernel(*args)`` for a kernel specialised on the literal kernel key ``key`` (one of
    ``args``). Through its dispatcher every call would re-run numba's typing to find the
    literal specialisation again (4-60 ms a call, measured); after the first call this goes
    straight to the compiled entry point of the one specialisation whose key matches.

    The first call in a process goes through ``_jit.compile_notice``: if ``kernel`` (or a
    kernel in ``also``, to be called right after it) has to compile, one line on stderr
    says so before the wait. Call this after every check of the input."""
    entry = _ENTRIES.get((id(kernel), key))
    if entry is not None:
        return entry(*args)
    out = compile_notice(kernel, key, *also)(*args)
    sigs = [s for s in kernel.overloads if any(
        isinstance(t, types.StringLiteral) and t.literal_value == key for t in s)]
    if len(sigs) == 1:
        _ENTRIES[(id(kernel), key)] = kernel.overloads[sigs[0]].entry_point
    return out


def _snapshot(key: Any) -> tuple[Any, Any, Any] | None:
    if not isinstance(key, types.StringLiteral):
        return None
    if key.literal_value not in _SNAPSHOTS:
        raise numba.errors.TypingError("unknown kernel key: call sim.dispatch.kernel_key()")
    return _SNAPSHOTS[key.literal_value]


def _chain(fns: list[Any], i: int = 0) -> Any:
    # if code == i: fns[i](...) elif code == i + 1: ... ; the last member is the fallback
    here = fns[i]
    if i == len(fns) - 1:
        def last(code: int, *args: Any) -> None:
            here(*args)
        return _closure(last)
    rest = _chain(fns, i + 1)

    def step(code: int, *args: Any) -> None:
        if code == i:
            here(*args)
        else:
            rest(code, *args)
    return _closure(step)


# --- controllers -------------------------------------------------------------------------

def control_step(key: str, code: int, G: np.ndarray, nl: int) -> None:
    """Run controller ``code`` (registration index) for lanes ``0:nl`` of group array
    ``G``, then the allocation pass (``control.constrained.allocation_pass``: the
    constrained allocation where a lane's controller vector asks for it): command ``G_U``,
    diagnostics ``G_AUX`` and ``G_ALLOC``, flags ``G_CFLAGS``. Compiled code only."""
    raise NotImplementedError("called from compiled code only")


@overload(control_step, jit_options=_OPTIONS)
def _control_step(key, code, G, nl):  # type: ignore[no-untyped-def]
    snap = _snapshot(key)
    if snap is None:
        return None
    chain = _chain([s.law for s in snap[0]])

    def impl(key, code, G, nl):  # type: ignore[no-untyped-def]
        chain(code, G, nl)
        allocation_pass(G, nl)
    return impl


# --- references --------------------------------------------------------------------------

def reference_step(key: str, code: int, t: float, G: np.ndarray, l: int, rp: int,
                   out: int) -> None:
    """Evaluate reference ``code`` at time ``t`` (s) for lane ``l``: parameters in the rows
    from ``rp`` (``layout.REF_PARAMS``), the reference written to the rows from ``out``
    (``layout.REFERENCE``). Compiled code only."""
    raise NotImplementedError("called from compiled code only")


@overload(reference_step, jit_options=_OPTIONS)
def _reference_step(key, code, t, G, l, rp, out):  # type: ignore[no-untyped-def]
    snap = _snapshot(key)
    if snap is None:
        return None
    chain = _chain([s.motion for s in snap[1]])

    def impl(key, code, t, G, l, rp, out):  # type: ignore[no-untyped-def]
        for k in range(L.NR):
            G[at(out + k, l)] = 0.0
        for k in range(3):
            G[at(out + L.R_POS0 + k, l)] = G[at(rp + L.RP_POS0 + k, l)]
            G[at(out + L.R_ATT0 + k, l)] = G[at(rp + L.RP_ATT0 + k, l)]
        tau = t - G[at(rp + L.RP_T_START, l)]
        if tau < 0.0:
            return
        chain(code, tau, G, l, rp, out)
    return impl


# --- disturbances ------------------------------------------------------------------------

def disturbance_step(key: str, t: float, G: np.ndarray, nl: int) -> None:
    """The external wrench rows ``G_EXT`` of lanes ``0:nl`` at time ``t`` (s): ``-0.0``
    (none), plus what every active disturbance adds. Compiled code only."""
    raise NotImplementedError("called from compiled code only")


def _disturbance_call(spec: DisturbanceSpec) -> Any:
    apply = spec.apply
    dp, ds = G_DP + spec.offset, G_DS + max(spec.state_offset, 0)

    def call(t: float, G: np.ndarray, nl: int) -> None:
        active = False
        for l in range(nl):
            active = active or G[at(dp, l)] != 0.0
        if active:
            apply(t, G, nl, dp, ds)
    return _closure(call)


def _sequence(calls: list[Any]) -> Any:
    if not calls:
        def nothing(t: float, G: np.ndarray, nl: int) -> None:
            pass
        return _closure(nothing)
    first, rest = calls[0], _sequence(calls[1:])

    def both(t: float, G: np.ndarray, nl: int) -> None:
        first(t, G, nl)
        rest(t, G, nl)
    return _closure(both)


@overload(disturbance_step, jit_options=_OPTIONS)
def _disturbance_step(key, t, G, nl):  # type: ignore[no-untyped-def]
    snap = _snapshot(key)
    if snap is None:
        return None
    seq = _sequence([_disturbance_call(s) for s in snap[2]])

    def impl(key, t, G, nl):  # type: ignore[no-untyped-def]
        for k in range(L.NEXT):
            for l in range(nl):
                G[at(G_EXT + k, l)] = L.EXT_NONE
        seq(t, G, nl)
    return impl
