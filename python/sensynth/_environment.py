"""The check of the environment settings the core reads, and who reports a bad one.

Importing :mod:`sensynth` checks ``SENSYNTH_THREADS``, ``SENSYNTH_PRODUCT`` and
``SENSYNTH_TIMINGS`` and raises :class:`~sensynth.errors.InvalidArgumentError` naming the
variable, so that a misspelt setting is never ignored. The ``sensynth`` command is the one
exception: its console script imports the package before the command line's error handling
runs, so there the check is left to :func:`sensynth.cli.main`, which reports a bad setting as
one line on stderr and exits 2, like any other bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import _core

#: The names of the ``sensynth`` console script (POSIX, Windows).
_SCRIPT_NAMES = ("sensynth", "sensynth.exe")


def check_environment() -> None:
    """Check the environment variables the core reads.

    Raises:
        InvalidArgumentError: A variable with a value outside its range (one line naming the
            variable and its value).
    """
    _core.check_environment()


def started_as_command() -> bool:
    """Is this process the ``sensynth`` command (its console script, or ``-m sensynth.cli``)?

    Read from ``sys.argv`` while the package is imported: a console script's ``argv[0]`` is its
    path; while ``-m`` looks for its module, ``argv[0]`` is ``"-m"`` and the module's name is in
    ``sys.orig_argv``.
    """
    argv = sys.argv
    if not argv:
        return False
    if Path(argv[0]).name in _SCRIPT_NAMES:
        return True
    if argv[0] == "-m":
        orig = list(getattr(sys, "orig_argv", []))
        return any(a == "-m" and b == "sensynth.cli" for a, b in zip(orig, orig[1:]))
    return False


__all__ = ["check_environment", "started_as_command"]
