"""Many surface-backend episodes at once: ``gymnasium.vector.AsyncVectorEnv`` over
:class:`~mantagrid.rl.reach_env.ReachEnv`, one process per environment.

Each process builds its own platform from the keyword arguments (so they must be picklable
and may not include ``platform``). ``reset(seed=s)`` seeds the environments ``s, s+1, ...``
(Gymnasium's rule), so a vector episode is as reproducible as a single one.
"""

from __future__ import annotations

import functools
from typing import Any

from gymnasium.vector import AsyncVectorEnv

from mantagrid.errors import ConfigError
from mantagrid.rl.reach_env import ReachEnv


def make_vector_env(n: int, *, context: str | None = None, **kwargs: Any) -> AsyncVectorEnv:
    """``n`` :class:`ReachEnv` (``kwargs``, backend ``surface`` unless given) in ``n``
    worker processes; ``context``: the multiprocessing start method (default: Python's)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"a vector env needs n >= 1 environments, got {n!r}")
    if "platform" in kwargs:
        raise ConfigError(
            "a vector env builds one platform per process: give backend (and its options), "
            "not platform"
        )
    factory = functools.partial(ReachEnv, **kwargs)
    return AsyncVectorEnv([factory] * n, context=context)
