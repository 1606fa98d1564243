"""The one writer of output files and folders: checked before work, committed all or nothing.

Every file or folder that ancf2d writes (the results JSON, ``--vtk`` folders, pictures,
animations, ``advise --write/--chart``, generated meshes) goes through a temporary of our own
naming in the target's folder, ``.NAME.ancf2d-PID-XXXXXXXX.tmp[SUFFIX]``, and a rename. A
:class:`Outputs` set stages several of them and renames them together at the end (with
SIGINT and SIGTERM held back during the renames), so a run that fails or is interrupted
leaves none of its outputs, not some.

Temporaries of our naming whose process is gone (a run killed by SIGKILL, a power cut) are
removed by the next write into the same folder; those of a live process (a concurrent run)
are left alone.

:func:`check_file_target` and :func:`check_folder_target` say, before any work, whether a path
can be written: not empty, not an existing folder where a file is wanted (or the reverse), not
under a regular file, and in a folder where a file can actually be created (tried, not
guessed from permission bits: root, read-only mounts and ACLs answer differently).
"""

from __future__ import annotations

import contextvars
import os
import re
import secrets
import shutil
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import ArgumentError, InputError, quote

__all__ = [
    "Outputs",
    "atomic_file",
    "atomic_folder",
    "check_file_target",
    "check_folder_target",
    "remove_stale",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: Marker in the names of our temporaries.
MARK = "ancf2d"
_CURRENT: contextvars.ContextVar[Outputs | None] = contextvars.ContextVar("outputs", default=None)
_STALE = re.compile(rf"^\..+\.{MARK}-(?P<pid>\d+)-[0-9a-f]{{8}}\.tmp")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temporary_name(target: Path, suffix: str = "") -> str:
    return f".{target.name}.{MARK}-{os.getpid()}-{secrets.token_hex(4)}.tmp{suffix}"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: someone else's live process
        return True
    return True


def remove_stale(folder: str | os.PathLike) -> list[Path]:
    """Remove temporaries of our naming in ``folder`` left by processes that are gone.

    Returns the removed paths. Errors (a folder we cannot list) are ignored: this is tidying.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        match = _STALE.match(entry.name)
        if match is None or _alive(int(match["pid"])):
            continue
        path = Path(entry.path)
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(path)
            else:
                path.unlink()
            removed.append(path)
        except OSError:
            pass
    return removed


# -- checks before work ------------------------------------------------------------------------


def _name(key: str, path) -> str:
    return f"{key} {quote(str(path))}" if key else quote(str(path))


def _bad_path(path, reason) -> ArgumentError:
    return ArgumentError("path", quote(str(path)), reason)


def _existing_ancestor(path: Path) -> Path:
    parent = Path(os.path.abspath(path)).parent
    while True:
        try:
            if parent.exists():
                break
        except OSError:  # a name too long, a loop of links
            pass
        parent = parent.parent
    if not parent.is_dir():
        raise _bad_path(path, f"{quote(str(parent))} is not a folder")
    return parent


def _try_create_in(folder: Path, path) -> None:
    probe = folder / _temporary_name(Path("probe"))
    try:
        fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
    except OSError as exc:
        raise _bad_path(path, f"cannot write in {quote(str(folder))}: "
                              f"{exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)


def _not_empty(path) -> Path:
    if path is None or str(path).strip() == "":
        raise ArgumentError("path", None, "empty file name")
    return Path(path)


def check_file_target(path) -> Path:
    """Raise :class:`~ancf2d.errors.ArgumentError` (``path = out: is a folder``) unless a file
    can be written at ``path``; return it.

    The command line says the same about its option (``--output out: is a folder``, see
    :meth:`~ancf2d.errors.ArgumentError.for_option`).

    Parameters
    ----------
    path : path-like
        The file to write (it may exist: it will be replaced).
    """
    path = _not_empty(path)
    if path.is_dir():
        raise _bad_path(path, "is a folder")
    if path.exists() and not path.is_file():
        raise _bad_path(path, "exists and is not a regular file")
    _try_create_in(_existing_ancestor(path), path)
    return path


def check_folder_target(path) -> Path:
    """Raise :class:`~ancf2d.errors.ArgumentError` unless a folder can be written (or created)
    at ``path``; return it."""
    path = _not_empty(path)
    if path.exists() and not path.is_dir():
        raise _bad_path(path, "exists and is not a folder")
    if path.is_dir():
        _try_create_in(path, path)  # files are renamed into it
    _try_create_in(_existing_ancestor(path), path)
    return path


# -- staging and committing ----------------------------------------------------------------------


class _Staged:
    __slots__ = ("target", "temporary", "folder")

    def __init__(self, target: Path, temporary: Path, folder: bool):
        self.target, self.temporary, self.folder = target, temporary, folder


class Outputs:
    """A set of output files and folders written to temporaries and renamed together.

    Use as a context manager: on a clean exit every staged output is committed (renamed onto
    its target), on an exception (or an interrupt) every temporary is removed, together with
    the folders this set created, and no target is touched. While the set is open, the
    module's writers (:func:`atomic_file`, :func:`atomic_folder`, :func:`write_with`, and so
    every writer of ancf2d) stage into it instead of renaming at once::

        with Outputs():
            write_text_atomic("r.json", text)      # staged
            write_vtk("out", model, state)         # staged
        # both renamed here, or neither
    """

    def __init__(self) -> None:
        self._staged: list[_Staged] = []
        self._created: list[Path] = []
        self._committed = False

    def _prepare(self, target, tidy: bool = True) -> Path:
        target = Path(target)
        parent = Path(os.path.abspath(target)).parent
        missing = []
        while not parent.exists():
            missing.append(parent)
            parent = parent.parent
        for folder in reversed(missing):
            folder.mkdir()
            self._created.append(folder)
        if tidy:
            remove_stale(target.parent)
        return target

    def file(self, target, suffix: str | None = None, tidy: bool = True) -> Path:
        """Stage the file ``target``; return the (existing, empty) temporary to write.

        ``suffix`` ends the temporary's name (default: the target's suffix), for writers that
        pick a format by it. ``tidy=False`` skips removing stale temporaries from the folder
        (:func:`remove_stale`), for writers of many files into one folder that tidy it once.
        """
        target = self._prepare(target, tidy)
        suffix = target.suffix if suffix is None else suffix
        temporary = target.parent / _temporary_name(target, suffix)
        fd = os.open(temporary, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666 & ~_umask())
        os.close(fd)
        self._staged.append(_Staged(target, temporary, False))
        return temporary

    def folder(self, target) -> Path:
        """Stage the folder ``target``; return the temporary folder to fill.

        A new target is the renamed temporary folder; into an existing folder each file is
        moved (files of the same name are replaced, others are left alone).
        """
        target = self._prepare(target)
        temporary = target.parent / _temporary_name(target)
        temporary.mkdir(mode=0o777 & ~_umask())
        self._staged.append(_Staged(target, temporary, True))
        return temporary

    def commit(self) -> list[Path]:
        """Rename every staged output onto its target, with SIGINT/SIGTERM held back."""
        held = {signal.SIGINT, signal.SIGTERM}
        try:
            previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
        except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX / thread
            previous = None
        try:
            for staged in self._staged:
                try:
                    self._commit_one(staged)
                except OSError as error:
                    raise InputError(f"{quote(str(staged.target))}: cannot write: "
                                     f"{quote(error.strerror or error)}") from None
            self._committed = True
        finally:
            if not self._committed:
                self.discard()
            if previous is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        return [staged.target for staged in self._staged]

    @staticmethod
    def _commit_one(staged: _Staged) -> None:
        if not staged.folder:
            os.chmod(staged.temporary, 0o666 & ~_umask())
            os.replace(staged.temporary, staged.target)
            return
        for item in staged.temporary.iterdir():
            os.chmod(item, 0o666 & ~_umask())
        if not staged.target.is_dir():
            try:
                os.rename(staged.temporary, staged.target)
                return
            except OSError:  # a concurrent run created it meanwhile: merge into it
                if not staged.target.is_dir():
                    raise
        for item in sorted(staged.temporary.iterdir()):
            os.replace(item, staged.target / item.name)
        staged.temporary.rmdir()

    def discard(self) -> None:
        """Remove every temporary and the folders this set created; nothing after a commit."""
        if self._committed:
            return
        for staged in self._staged:
            if staged.folder:
                shutil.rmtree(staged.temporary, ignore_errors=True)
            else:
                staged.temporary.unlink(missing_ok=True)
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                pass
        self._staged.clear()
        self._created.clear()

    def __enter__(self) -> Outputs:
        self._token = _CURRENT.set(self)
        return self

    def __exit__(self, kind, value, traceback) -> None:
        _CURRENT.reset(self._token)
        if kind is None:
            self.commit()
        else:
            self.discard()


@contextmanager
def atomic_file(path, suffix: str | None = None, tidy: bool = True) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success rename it onto ``path``.

    Inside an open :class:`Outputs` set the file is staged there (renamed at its commit).
    ``tidy``: see :meth:`Outputs.file`.
    """
    current = _CURRENT.get()
    if current is not None:
        yield current.file(path, suffix, tidy)
        return
    with Outputs() as outputs:
        yield outputs.file(path, suffix, tidy)


@contextmanager
def atomic_folder(path) -> Iterator[Path]:
    """Yield a temporary folder next to ``path``; on success move it (or its files) there.

    Inside an open :class:`Outputs` set the folder is staged there (moved at its commit).
    """
    current = _CURRENT.get()
    if current is not None:
        yield current.folder(path)
        return
    with Outputs() as outputs:
        yield outputs.folder(path)


def write_text_atomic(path, text: str, tidy: bool = True) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (staged inside an :class:`Outputs`)."""
    return write_bytes_atomic(path, text.encode("utf-8"), tidy)


def write_bytes_atomic(path, data: bytes, tidy: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (staged inside an :class:`Outputs`)."""
    return write_with(path, lambda temporary: Path(temporary).write_bytes(data), tidy=tidy)


def write_with(path, write: Callable[[Path], object], suffix: str | None = None,
               tidy: bool = True) -> Path:
    """Call ``write(temporary)`` and rename the result onto ``path`` (or stage it).

    ``suffix`` ends the temporary's name (default: the target's), for writers that choose a
    format by the file name; ``tidy``: see :meth:`Outputs.file`.
    """
    with atomic_file(path, suffix, tidy) as temporary:
        write(temporary)
    return Path(path)


@contextmanager
def writing(key: str, path) -> Iterator[None]:
    """Turn an ``OSError`` while writing the output ``path`` into a one-line InputError.

    For the command lines, around the writes of their options: the message names the option
    and the target (not the temporary): ``--vtk out: cannot write: No space left on device``.
    """
    try:
        yield
    except OSError as error:
        raise InputError(f"{_name(key, path)}: cannot write: "
                         f"{quote(error.strerror or error)}") from None
