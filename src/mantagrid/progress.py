"""Progress display helpers shared by the long-running jobs."""

from __future__ import annotations


class NullProgress:
    """A do-nothing stand-in for a rich ``Progress`` context when progress is off."""

    def __enter__(self) -> NullProgress:
        return self

    def __exit__(self, *args: object) -> None:
        return None
