"""The threads of the core's parallel passes (product, attractors, WS/allow, arena rows)."""

from __future__ import annotations

from . import _core
from .errors import InvalidArgumentError


def set_threads(threads: int | None) -> None:
    """Use ``threads`` threads (1 to 64) in the core's parallel passes, in this process.

    ``None`` restores the default: ``SENSYNTH_THREADS`` when set, else the cores (at most 8).
    Results do not depend on it; a process that shares the machine with others (a sweep's
    workers, jobs on a cluster node) should use its share of the cores.

    Raises:
        InvalidArgumentError: ``threads`` is not an integer from 1 to 64 or None.
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)):
        raise InvalidArgumentError(
            f"set_threads(): threads must be an integer from 1 to 64 or None, not {threads!r}"
        )
    _core.set_threads(threads)


def threads() -> int:
    """The number of threads the core's parallel passes use now."""
    return int(_core.threads())
