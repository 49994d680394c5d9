"""Writing output files all at once or not at all.

:func:`atomic_write` writes a regular file through a temporary file in the target's own
directory (a unique name from :func:`tempfile.mkstemp`, so two writers of one target never
share it) and renames it into place with :func:`os.replace`: a reader sees the old file or the
new one, never half of one, and an interrupted or failed write (including ``KeyboardInterrupt``)
removes the temporary file and leaves the target as it was.

The target must be a regular file or not exist yet. A directory is refused. An existing
special file (a FIFO, ``/dev/stdout``, ``/dev/null``) is written directly: renaming over it
would replace the device or pipe with a plain file, which is never what ``--gif /dev/stdout``
means, and such a target has no "half-written" state a later reader could see.

Every failure is an :class:`OutputError` whose message is one line naming the path.

A command that writes several files writes them inside :func:`together`: each is written to
its temporary file as above, but all are renamed into place only when the block ends without
an error, so a failed command leaves none of them behind (and no temporary file). Special
targets are written at the end too, before any rename: one that fails (``/dev/full``) leaves
no regular target written.
"""

from __future__ import annotations

import io
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from .errors import OutputError


@dataclass(frozen=True)
class _Staged:
    """A file written inside :func:`together`, put in place when the block ends."""

    target: Path
    #: The temporary file to rename onto a regular target.
    tmp: str | None = None
    #: The content of a special target (a FIFO, ``/dev/stdout``), written at the end.
    data: bytes | str | None = None


_batch: ContextVar[list[_Staged] | None] = ContextVar("sensynth_output_batch", default=None)


@contextmanager
def together() -> Iterator[None]:
    """Write the files of this block (:func:`atomic_write`) all at its end, or none of them.

    Each file is written in full to a temporary file in its own directory as it comes; when
    the block ends without an error the temporary files are renamed into place (and special
    targets written), and when it raises (a file that cannot be written, any other error,
    ``KeyboardInterrupt``) they are removed and every target is left as it was. A nested block
    joins the outer one.

    Raises:
        OutputError: A file cannot be put in place at the end (those not yet renamed are
            removed).
    """
    if _batch.get() is not None:
        yield
        return
    staged: list[_Staged] = []
    token = _batch.set(staged)
    try:
        yield
    except BaseException:
        _discard(staged)
        raise
    finally:
        _batch.reset(token)
    _commit(staged)


def _discard(staged: list[_Staged]) -> None:
    for s in staged:
        if s.tmp is not None:
            try:
                os.unlink(s.tmp)
            except OSError:
                pass


def _commit(staged: list[_Staged]) -> None:
    # Special targets first: they are the writes that can still fail (/dev/full, a pipe whose
    # reader is gone), and until they succeed no regular target has been touched; a failure
    # removes every temporary file. The renames come last (they do not fail on a checked
    # directory).
    for s in staged:
        if s.data is None:
            continue
        binary = isinstance(s.data, bytes)
        try:
            with open(s.target, "wb" if binary else "w", encoding=None if binary else "utf-8") as f:
                f.write(s.data)
        except OSError as e:
            _discard(staged)
            raise OutputError(f"{s.target}: cannot write: {_reason(e)}") from None
    for i, s in enumerate(staged):
        if s.tmp is None:
            continue
        try:
            os.replace(s.tmp, s.target)
        except OSError as e:
            _discard(staged[i:])
            raise OutputError(f"{s.target}: cannot write: {_reason(e)}") from None


def _umask() -> int:
    # os.umask can only be read by setting it; the CLI is single-threaded at this point.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _reason(e: OSError) -> str:
    return e.strerror or str(e)


def check_target(path: str | Path) -> Path:
    """Check that ``path`` can be written (without writing it); returns it as a Path.

    Raises:
        OutputError: The path is a directory, or its directory is missing or not writable.
    """
    p = Path(path)
    if str(path) == "" or p.name == "":
        raise OutputError(f"{path!s}: not a file name")
    try:
        st = p.stat()
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as e:
        raise OutputError(f"{p}: cannot write: {_reason(e)}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{p}: is a directory, not a file")
        if not stat.S_ISREG(st.st_mode):
            if not os.access(p, os.W_OK):
                raise OutputError(f"{p}: cannot write: permission denied")
            return p
    parent = p.parent
    if not parent.is_dir():
        what = "is not a directory" if parent.exists() else "does not exist"
        raise OutputError(f"{p}: cannot write: directory {parent} {what}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{p}: cannot write: directory {parent} is not writable")
    return p


def atomic_write(path: str | Path, write: Callable[[IO[Any]], object], *, binary: bool) -> None:
    """Write a file by calling ``write(f)`` on an open file, all at once or not at all.

    Args:
        path: The target (a regular file, new or replaced, or a special file written directly).
        write: Writes the content to the open file it is given.
        binary: Open the file in binary mode (else text, UTF-8).

    Raises:
        OutputError: The target is a directory, its directory is missing or not writable, or
            the write failed (the temporary file is removed and the target left unchanged).

    Inside :func:`together` the file is put in place when the block ends.
    """
    p = check_target(path)
    mode = "wb" if binary else "w"
    encoding = None if binary else "utf-8"
    batch = _batch.get()
    if p.exists() and not p.is_file():
        if batch is not None:
            buf: io.BytesIO | io.StringIO = io.BytesIO() if binary else io.StringIO()
            write(buf)
            batch.append(_Staged(p, data=buf.getvalue()))
            return
        try:
            with open(p, mode, encoding=encoding) as f:
                write(f)
        except OSError as e:
            raise OutputError(f"{p}: cannot write: {_reason(e)}") from None
        return
    try:
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    except OSError as e:
        raise OutputError(f"{p}: cannot write: {_reason(e)}") from None
    try:
        with os.fdopen(fd, mode, encoding=encoding) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file private (0600); the result gets the usual permissions.
        os.chmod(tmp, 0o666 & ~_umask())
        if batch is not None:
            batch.append(_Staged(p, tmp=tmp))
            return
        os.replace(tmp, p)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise OutputError(f"{p}: cannot write: {_reason(e)}") from None
        raise


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write`)."""
    atomic_write(path, lambda f: f.write(text), binary=False)


__all__ = ["OutputError", "atomic_write", "check_target", "together", "write_text"]
