"""Registries of plug-ins: controllers, references, disturbances.

A registry maps a plug-in's TOML ``type`` name to its declaration (a spec object), in the
order of registration, as Gymnasium's ``register``/``make`` map ids to constructors. The
core never lists the members: the compiled closed loop dispatches over whatever is
registered (``sim.dispatch``), the scenario reader and writer ask the member for its
config, and the tests run over every member.

A plug-in registers itself when its module is imported; the built-in ones are imported by
their package (``rotorlab.control``, ``rotorlab.references``, ``rotorlab.disturbances``).
Registering changes the registry's ``signature``, so kernels compiled for the old set are
never used for the new one.
"""

from __future__ import annotations

import hashlib
import sys
import uuid
from pathlib import Path
from typing import Generic, Iterator, Protocol, TypeVar

from .errors import ConfigError

_PACKAGE = Path(__file__).parent
_PROCESS_TOKEN = uuid.uuid4().hex[:12]


class Spec(Protocol):
    """What every plug-in declaration has: its TOML ``type`` name and the module that
    declares it (``__name__`` there)."""

    name: str
    module: str


S = TypeVar("S", bound=Spec)


class Registry(Generic[S]):
    """Plug-in declarations of one kind, by name, in registration order."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._specs: dict[str, S] = {}

    def register(self, spec: S) -> S:
        """Add ``spec`` (its ``name`` must be new); returns it."""
        if not spec.name.isidentifier():
            raise ValueError(f"{self.kind} name {spec.name!r} must be an identifier")
        if spec.name in self._specs:
            raise ValueError(f"a {self.kind} named {spec.name!r} is registered already")
        self._specs[spec.name] = spec
        return spec

    def get(self, name: object, source: str = "(python)", key: str = "type") -> S:
        """The spec registered as ``name``, else a ``ConfigError`` listing the known ones."""
        if not isinstance(name, str) or name not in self._specs:
            raise ConfigError(source, key, f"unknown {self.kind} {name!r} (known: "
                              f"{', '.join(self._specs)})")
        return self._specs[name]

    def spec_of(self, config: object, key: str | None = None) -> S:
        """The member whose config class ``config`` is an instance of, else a
        ``ConfigError`` (``(python)``, ``key`` or the kind) listing the known ones."""
        for s in self._specs.values():
            if type(config) is getattr(s, "config", None):
                return s
        raise ConfigError("(python)", key or self.kind, f"{type(config).__name__} is not the "
                          f"config of a registered {self.kind} (known: "
                          f"{', '.join(self._specs)})")

    def code(self, name: str) -> int:
        """The member's index in registration order (how the kernels select it)."""
        return list(self._specs).index(name)

    def names(self) -> list[str]:
        """Registered names, in registration order."""
        return list(self._specs)

    def __iter__(self) -> Iterator[S]:
        return iter(list(self._specs.values()))

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def signature(self) -> str:
        """The registered names, each with a hash of its module's source when that module
        lives outside the rotorlab package (whose sources key the compile cache already)."""
        parts = []
        for s in self._specs.values():
            parts.append(s.name + _outside_hash(s))
        return ",".join(parts)


def _outside_hash(spec: object) -> str:
    # "" for a plug-in inside the package; else "@" and a hash of its module's file (a
    # module with no file gets a fresh token per process: never a stale cached kernel)
    module = sys.modules.get(getattr(spec, "module", ""))
    path = getattr(module, "__file__", None)
    if path is None:
        return "@" + _PROCESS_TOKEN
    p = Path(path).resolve()
    if p.is_relative_to(_PACKAGE.resolve()):
        return ""
    try:
        return "@" + hashlib.sha256(p.read_bytes()).hexdigest()[:12]
    except OSError:
        return "@" + _PROCESS_TOKEN
