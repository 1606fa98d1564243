"""Reading input files (scene, mesh) defensively: regular files of a bounded size only.

Errors are :class:`~ancf2d.errors.FileError` (a ``ValueError`` whose message starts with the
file's name); the scene layer says the same as an ``InputError``.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import FileError, quote


def read_input_file(path: str | os.PathLike, max_bytes: int, what: str) -> bytes:
    """The bytes of an input file: a regular file of at most ``max_bytes``.

    A device (``/dev/zero``), a FIFO or a folder is refused before it is opened (a FIFO would
    block, a device never end), and at most ``max_bytes + 1`` bytes are read.

    Raises
    ------
    FileError
        Naming the file: missing, not a regular file, too large, unreadable.
    """
    path = check_input_file(path, max_bytes, what)
    try:
        with open(path, "rb") as stream:
            data = stream.read(max_bytes + 1)
    except OSError as exc:
        raise FileError(path, f"cannot read {what}: {quote(exc.strerror or exc)}") from None
    if len(data) > max_bytes:
        raise FileError(path, f"{what} is more than the {max_bytes:,} bytes allowed")
    return data


def check_input_file(path: str | os.PathLike, max_bytes: int, what: str) -> Path:
    """Raise :class:`~ancf2d.errors.FileError` unless ``path`` is a regular file of at most
    ``max_bytes``.

    A device (``/dev/zero``), a FIFO or a folder is refused without opening it (a FIFO would
    block, a device never end).
    """
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise FileError(path, f"{what} not found") from None
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise FileError(path, f"cannot read {what}: {quote(reason)}") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file"
        raise FileError(path, f"cannot read {what}: it is {kind}")
    if info.st_size > max_bytes:
        raise FileError(path, f"{what} is {info.st_size:,} bytes, more than the "
                              f"{max_bytes:,} allowed")
    return path
