"""What a run folder records about the environment: versions, git SHA, command line."""

from __future__ import annotations

import datetime as dt
import subprocess
import sys
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

GIT_TIMEOUT_S = 2.0


def git_sha(directory: Path | None = None) -> str | None:
    """``git rev-parse HEAD`` in ``directory`` (default: this package's), or None."""
    where = directory if directory is not None else Path(__file__).resolve().parent
    try:
        done = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=where,
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    sha = done.stdout.strip()
    if done.returncode != 0 or not sha:
        return None
    return sha


def package_version(name: str) -> str | None:
    """Installed version of a distribution (without importing it), or None."""
    try:
        return importlib_metadata.version(name)
    except importlib_metadata.PackageNotFoundError:
        return None


def utc_now() -> dt.datetime:
    return dt.datetime.now(dt.timezone.utc)


def environment_metadata(seed: int | None, start: dt.datetime) -> dict[str, Any]:
    """The initial ``metadata.json`` of a run that starts at ``start``."""
    from mantagrid import __version__

    return {
        "mantagrid_version": __version__,
        "git_sha": git_sha(),
        "seed": seed,
        "start_time": start.isoformat(timespec="microseconds"),
        "end_time": None,
        "status": "running",
        "argv": list(sys.argv),
        "python_version": sys.version.split()[0],
        "packages": {name: package_version(name) for name in ("numpy", "mujoco", "pyarrow")},
    }
