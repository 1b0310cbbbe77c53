"""Gymnasium environments of both vehicles (``docs/envs.md``), needing the optional
``gymnasium`` (``pip install rotorlab[gym]``).

``import rotorlab`` registers them when gymnasium is installed, so that
``gymnasium.make("rotorlab/QuadHover-v0")`` and ``gymnasium.make_vec(..., num_envs=N)``
(the batch-kernel vector env) work; the classes themselves (``rotorlab.envs.env``) are
imported only when an environment is made. Ids: ``rotorlab/{Quad,Tilt}{Hover,Waypoint,
Track}-v0``; keywords of ``core.EnvConfig`` (``action``, ``reward``, ``randomize``, ...)
pass through ``make``.
"""

from __future__ import annotations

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
