"""Atomic output files: a run killed at any moment leaves the old file or the new one.

Every writer above the onboard core goes through :func:`atomic_path` (a file) or
:func:`atomic_directory` (a directory, such as a ROS 2 bag): it hands out a temporary name
in the destination's directory (same file system, so the final :func:`os.replace` is
atomic), and moves it into place only when the body finished without an exception.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "atomic_directory",
    "atomic_path",
    "default_file_mode",
    "write_json_atomic",
    "write_text_atomic",
]


def _umask() -> int:
    """The process's file-mode creation mask.

    Read from ``/proc/self/status`` where there is one (Linux), so that nothing changes;
    elsewhere :func:`os.umask` is set and put back at once.
    """
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def default_file_mode() -> int:
    """The mode a new file gets from ``open()``: ``0o666`` less the umask (``0o644`` usually)."""
    return 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, make_parents: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path`` that replaces it when the block succeeds.

    The file ends with the mode any file the user writes gets (``0o666`` less the umask),
    not the ``0o600`` of a temporary file, so that a results folder shared with other users
    or a web server stays readable.

    Parameters
    ----------
    path
        The destination.
    make_parents
        Create the destination's directory if it is missing; ``False``: an
        :class:`OSError` then, nothing created.

    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     dest = pathlib.Path(d) / "out.txt"
    ...     with atomic_path(dest) as tmp:
    ...         _ = tmp.write_text("done")
    ...     dest.read_text()
    'done'
    """
    dest = Path(path)
    if make_parents:
        dest.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp = Path(name)
    os.chmod(tmp, default_file_mode())
    try:
        yield tmp
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            tmp.unlink()


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A path for a directory the block creates, moved to ``path`` when the block succeeds.

    The path handed out does not exist yet; it lies in a hidden directory beside ``path``
    (``0o700``, removed afterwards with anything left in it), so the directory made there
    gets the user's usual mode. ``path`` must not exist: a directory that is not empty
    cannot be replaced atomically.

    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as d:
    ...     dest = pathlib.Path(d) / "bag"
    ...     with atomic_directory(dest) as work:
    ...         work.mkdir()
    ...         _ = (work / "data").write_text("done")
    ...     (dest / "data").read_text(), sorted(p.name for p in pathlib.Path(d).iterdir())
    ('done', ['bag'])
    """
    dest = Path(path)
    holder = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    try:
        work = holder / dest.name
        yield work
        os.replace(work, dest)
    finally:
        shutil.rmtree(holder, ignore_errors=True)


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json_atomic(path: str | os.PathLike[str], value: Any) -> Path:
    """Write ``value`` as indented JSON to ``path`` atomically; returns the path."""
    return write_text_atomic(path, json.dumps(value, indent=2, sort_keys=False) + "\n")
