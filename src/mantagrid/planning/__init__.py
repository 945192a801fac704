"""Module-level planning (pure: no MuJoCo, no hardware).

Single objects: :func:`manhattan_route`. Many objects: :func:`plan` (prioritized
space-time A* with a complete LaCAM fallback) under a :class:`SeparationPolicy`.

Imports numpy, ``layout`` and ``errors`` only.
"""

from mantagrid.planning.planner import Plan, PlannerLimits, plan
from mantagrid.planning.problem import (
    POLICY_KINDS,
    PlanProblem,
    PlanTask,
    PolicyKind,
    SeparationPolicy,
    build_problem,
)
from mantagrid.planning.routes import ManhattanRouter, ModuleRouter, manhattan_route

__all__ = [
    "POLICY_KINDS",
    "ManhattanRouter",
    "ModuleRouter",
    "Plan",
    "PlanProblem",
    "PlanTask",
    "PlannerLimits",
    "PolicyKind",
    "SeparationPolicy",
    "build_problem",
    "manhattan_route",
    "plan",
]
