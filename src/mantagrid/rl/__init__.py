"""Learning environments (the ``rl`` extra: gymnasium, pettingzoo); ``docs/rl.md``.

Importing this package registers the Gymnasium ids (:func:`register_envs`), the Gymnasium
convention, so ``gymnasium.make("mantagrid.rl:mantagrid/Reach-v0")`` works from anywhere,
and ``gymnasium.make("mantagrid/Reach-v0")`` after ``import mantagrid.rl``:

* ``mantagrid/Reach-v0``: :class:`~mantagrid.rl.reach_env.ReachEnv` with height actions;
* ``mantagrid/ReachTilt-v0``: the same with module-level tilt actions.

Keyword arguments of ``gymnasium.make`` go to :class:`ReachEnv` (``grid``, ``backend``,
``obj``, ...); :func:`make_vector_env` runs several in processes. :class:`ModulesEnv` (one
PettingZoo agent per module) is imported on first use, so only it needs pettingzoo. Nothing
outside this package imports gymnasium or pettingzoo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from mantagrid.errors import require_extra

require_extra("gymnasium", "rl")

import gymnasium  # noqa: E402

from mantagrid.rl.reach_env import ReachEnv  # noqa: E402
from mantagrid.rl.vector import make_vector_env  # noqa: E402

if TYPE_CHECKING:
    from mantagrid.rl.modules_env import ModulesEnv

ENV_IDS: dict[str, dict[str, object]] = {
    "mantagrid/Reach-v0": {"action": "heights"},
    "mantagrid/ReachTilt-v0": {"action": "tilt"},
}
"""The registered ids and the :class:`ReachEnv` arguments each one fixes."""


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (again: no-op)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="mantagrid.rl.reach_env:ReachEnv",
                kwargs=dict(kwargs),
            )


register_envs()


def __getattr__(name: str) -> Any:
    """``ModulesEnv`` on first use: only it needs pettingzoo."""
    if name == "ModulesEnv":
        require_extra("pettingzoo", "rl")
        from mantagrid.rl.modules_env import ModulesEnv

        return ModulesEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["ENV_IDS", "ModulesEnv", "ReachEnv", "make_vector_env", "register_envs"]
