"""Sub-commands of ``mantagrid`` that live in their own modules.

Each module exposes ``register(app)``, which adds its commands (or a command group) to the
top-level Typer app; :func:`register_all` is called once by :mod:`mantagrid.cli`. Modules
import their heavy dependencies inside the command functions, so ``mantagrid --help`` stays
fast and needs no optional extra. Commands may import anything in mantagrid except the
test harnesses (``mantagrid.testing``).
"""

from __future__ import annotations

import importlib

import typer

COMMAND_MODULES: tuple[str, ...] = (
    "model",
    "reach",
    "run",
    "experiment",
    "mocap",
    "hardware",
    "plan",
    "surface",
    "fabric",
    "view",
    "replay",
    "reproduce",
)


def register_all(app: typer.Typer) -> None:
    """Register every sub-command module's commands on ``app``."""
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"mantagrid.commands.{name}")
        module.register(app)
