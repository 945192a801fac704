"""Module-level planning (pure: no MuJoCo, no hardware)."""

from mantagrid.planning.routes import ManhattanRouter, ModuleRouter, manhattan_route

__all__ = ["ManhattanRouter", "ModuleRouter", "manhattan_route"]
