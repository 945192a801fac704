"""Which executor runs an experiment's trials: ``--executor local|ray`` and ``--address``,
checked before any work (pure: imports neither Ray nor the runner;
:mod:`mantagrid.experiments.executors` runs them)."""

from __future__ import annotations

import re
from dataclasses import dataclass

from mantagrid.errors import ConfigError, require_extra

EXECUTORS = ("local", "ray")
"""The values of ``--executor``."""
CLUSTER_EXTRA = "cluster"
"""The extra that installs Ray: ``pip install 'mantagrid[cluster]'``."""
LOCAL_ADDRESS = "local"
"""``--address local`` (the default under Ray): start a local Ray instance for the run."""

_HOST = r"[A-Za-z0-9](?:[A-Za-z0-9.\-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\]"
_ADDRESS = re.compile(rf"^(?:ray://)?(?P<host>{_HOST}):(?P<port>[0-9]{{1,5}})$")


def check_address(address: str) -> str:
    """``address`` as given if it is one Ray can be pointed at: ``local`` (start a local
    instance), ``auto`` (the cluster this machine belongs to), ``HOST:PORT`` (a running
    cluster's head, as ``ray start --head`` prints it) or ``ray://HOST:PORT`` (Ray Client);
    a :class:`~mantagrid.errors.ConfigError` naming them otherwise."""
    if address in (LOCAL_ADDRESS, "auto"):
        return address
    match = _ADDRESS.match(address)
    if match is not None and 1 <= int(match["port"]) <= 65535:
        return address
    raise ConfigError(
        f"--address: give local, auto, HOST:PORT (a running Ray cluster's head) or "
        f"ray://HOST:PORT (Ray Client), not {address!r}"
    )


@dataclass(frozen=True)
class ExecutorSpec:
    """Which executor runs the trials, and for Ray the cluster's address."""

    kind: str = "local"
    address: str | None = None
    """Ray only: None or ``local`` starts a local instance; see :func:`check_address`."""

    def __post_init__(self) -> None:
        if self.kind not in EXECUTORS:
            raise ConfigError(f"--executor: local or ray, not {self.kind!r}")
        if self.address is not None:
            if self.kind != "ray":
                raise ConfigError("--address is for --executor ray (where the Ray cluster is)")
            check_address(self.address)

    @property
    def starts_local_instance(self) -> bool:
        return self.kind == "ray" and self.address in (None, LOCAL_ADDRESS)


def executor_spec(kind: str = "local", address: str | None = None) -> ExecutorSpec:
    """The executor a command asked for, checked before any work: a bad kind or address is
    a :class:`~mantagrid.errors.ConfigError`, Ray missing a
    :class:`~mantagrid.errors.MissingExtraError` naming ``pip install 'mantagrid[cluster]'``."""
    spec = ExecutorSpec(kind, address)
    if spec.kind == "ray":
        require_extra("ray", CLUSTER_EXTRA)
    return spec
