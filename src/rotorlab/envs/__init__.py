"""Gymnasium environments of both vehicles (``docs/envs.md``), needing the optional
``gymnasium`` (``pip install rotorlab[gym]``).

After ``import rotorlab``, ``gymnasium.make("rotorlab/QuadHover-v0")`` and
``gymnasium.make_vec(..., num_envs=N)`` (the batch-kernel vector env) work, and
``import rotorlab`` does not import gymnasium for it (about 0.3 s): when gymnasium is
already imported the ids are registered at once, otherwise right after gymnasium's own
import (``register_when_imported``). The classes themselves (``rotorlab.envs.env``) are
imported only when an environment is made. Ids: ``rotorlab/{Quad,Tilt}{Hover,Waypoint,
Track}-v0``; keywords of ``core.EnvConfig`` (``action``, ``reward``, ``randomize``, ...)
pass through ``make``.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from importlib.machinery import ModuleSpec
from typing import Any, Callable

from .core import TASKS, VEHICLES

ENV_IDS: dict[str, dict[str, str]] = {
    f"rotorlab/{v.capitalize()}{t.capitalize()}-v0": {"vehicle": v, "task": t}
    for v in VEHICLES for t in TASKS}
"""Every registered id and the keywords it stands for."""


def register_envs() -> bool:
    """Register ``ENV_IDS`` with Gymnasium (again is harmless); False when gymnasium is
    not installed."""
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:
        return False

    for env_id, kwargs in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point="rotorlab.envs.env:RotorlabEnv",
                     vector_entry_point="rotorlab.envs.env:RotorlabVectorEnv",
                     kwargs=dict(kwargs))
    return True


class _RunAfter(importlib.abc.Loader):
    """A module's own loader, then ``callback`` once the module has run."""

    def __init__(self, loader: Any, callback: Callable[[], Any]) -> None:
        self._loader, self._callback = loader, callback

    def __getattr__(self, name: str) -> Any:     # resources, source, ...: the real loader's
        return getattr(self._loader, name)

    def create_module(self, spec: ModuleSpec) -> Any:
        return self._loader.create_module(spec)

    def exec_module(self, module: Any) -> None:
        self._loader.exec_module(module)
        self._callback()


class _AfterImport(importlib.abc.MetaPathFinder):
    """Finds nothing itself: on the first import of ``name`` it takes itself off
    ``sys.meta_path`` and hands back the spec the other finders give, its loader wrapped
    so that ``callback`` runs after the module has."""

    def __init__(self, name: str, callback: Callable[[], Any]) -> None:
        self.name, self.callback = name, callback

    def find_spec(self, fullname: str, path: Any = None,
                  target: Any = None) -> ModuleSpec | None:
        if fullname != self.name:
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _RunAfter(spec.loader, self.callback)
        return spec


def run_after_import(name: str, callback: Callable[[], Any]) -> None:
    """``callback()`` now if the top-level module ``name`` is imported, else right after
    its first import (nothing is imported here); the same callback asked for twice before
    then runs once."""
    if name in sys.modules:
        callback()
    elif not any(isinstance(f, _AfterImport) and f.name == name and f.callback == callback
                 for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterImport(name, callback))


def register_when_imported() -> None:
    """Register the environments once gymnasium is imported (``run_after_import``)."""
    run_after_import("gymnasium", register_envs)
