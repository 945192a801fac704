"""The reward of the learning environments (pure).

Per control period and object::

    r = progress_per_m × (d_before − d_after) − step_penalty
        + success_bonus   (the period the object reaches its target by the executor's rule)
        − lost_penalty    (the period it is lost; that period's progress term is dropped)

where ``d`` is the tracked distance to the target. The progress term is a potential
difference: over an episode it sums to ``progress_per_m × (d_start − d_end)``, so dropping
the object off the edge never pays (it costs ``lost_penalty``) and hovering near the target
earns nothing until the object settles there.
"""

from __future__ import annotations

from pydantic import Field

from mantagrid.configuration import ConfigModel


class RewardConfig(ConfigModel):
    """Weights of the reward (see the module docstring)."""

    progress_per_m: float = Field(10.0, ge=0.0, description="per metre closer to the target")
    success_bonus: float = Field(10.0, ge=0.0, description="once, when reached")
    lost_penalty: float = Field(10.0, ge=0.0, description="once, when lost")
    step_penalty: float = Field(0.0, ge=0.0, description="every period")


def step_reward(
    config: RewardConfig,
    distance_before_m: float,
    distance_after_m: float,
    *,
    reached: bool,
    lost: bool,
) -> float:
    """One period's reward for one object."""
    if lost:
        return float(-config.step_penalty - config.lost_penalty)
    reward = config.progress_per_m * (distance_before_m - distance_after_m) - config.step_penalty
    if reached:
        reward += config.success_bonus
    return float(reward)
