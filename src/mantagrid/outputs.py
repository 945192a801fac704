"""Output paths checked before the work: a command that would fail to write its result
after minutes of simulation fails at once instead, with one line.

- :func:`check_output_file`: a file to write (``--out FILE``, ``--xml FILE``): not an
  existing folder, and its folder exists or can be created;
- :func:`check_output_folder`: a folder to write into (``--out DIR``, ``--runs-dir``): not an
  existing file, and it exists or can be created.

"Can be created" means that the nearest existing folder above it is a folder that this
process may write; nothing is created here (the writer creates the missing folders).
"""

from __future__ import annotations

import os
from pathlib import Path

from mantagrid.errors import ConfigError


def _check_creatable(folder: Path, what: str, path: Path) -> None:
    """Raise unless ``folder`` exists as a folder or can be created."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{what} {path} cannot be written: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {path} cannot be written: folder {existing} is not writable")


def check_output_file(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` as a :class:`Path` if a file can be written there; :class:`ConfigError`
    naming ``what`` (for instance ``--xml``) otherwise."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what} {path} is a folder: give the name of a file to write")
    _check_creatable(path.parent, what, path)
    return path


def check_output_folder(path: str | os.PathLike[str], what: str) -> Path:
    """``path`` as a :class:`Path` if it is, or can become, a folder to write into;
    :class:`ConfigError` naming ``what`` (for instance ``--out``) otherwise."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{what} {path} is a file: give a folder (it is created if missing)")
    _check_creatable(path, what, path)
    return path
