"""The files a user names: one reader for every file cegis reads, and the checks of every path
it writes.

Reading: only regular files (a FIFO would hang the reader, /dev/zero would fill the memory),
at most `limit` bytes, opened without blocking; every failure is a one-line `FileError` that
says why without quoting the file's contents. Writing: an output file must not be a directory
or a special file and its folder must exist; an output folder must not be a file; a JSON record
is written whole or not at all (`write_json`).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import stat
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError

MAX_SOURCE_BYTES = 1_000_000  # a .scn or .mtl file
MAX_TRACE_BYTES = 100_000_000  # a CSV trace for `cegis monitor`
LOCK = ".lock"  # in a run folder while a process works in it (FolderLock)


class FileError(CegisError):
    """A file that cannot be read; `reason` says why ("not a regular file", ...)."""

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        super().__init__(f"{path}: {reason}")
        self.path = str(path)
        self.reason = reason


class NotText(FileError):
    """A file whose bytes are not UTF-8 text."""


def read_bytes(path: str | os.PathLike[str], limit: int) -> bytes:
    """The bytes of the regular file at `path` (symlinks followed), at most `limit` of them."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as error:
        raise FileError(path, f"cannot read: {error.strerror or error}") from None
    except ValueError:  # a NUL character in the path
        raise FileError(repr(str(path)), "not a file name (it holds a NUL character)") from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise FileError(path, "not a regular file (a folder, device or pipe)")
        with os.fdopen(fd, "rb", closefd=False) as stream:
            data = stream.read(limit + 1)
    except OSError as error:
        raise FileError(path, f"cannot read: {error.strerror or error}") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise FileError(path, f"larger than {limit:,} bytes, the limit for this kind of file")
    return data


def read_text(path: str | os.PathLike[str], limit: int = MAX_SOURCE_BYTES) -> str:
    """The UTF-8 text of the regular file at `path` (a byte-order mark is dropped)."""
    data = read_bytes(path, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise NotText(path, "not UTF-8 text") from None


def output_file(path: str | os.PathLike[str], flag: str) -> Path:
    """`path` as a file to write: its folder must exist and be writable, and it must not be a
    folder, a device or a pipe (writing to a pipe would block)."""
    out = _named(path, flag)
    if out.is_dir():
        raise CegisError(f"{flag}: {out} is a folder; name a file in it")
    if out.exists() and not out.is_file():
        raise CegisError(f"{flag}: {out} is not a regular file")
    folder = out.resolve().parent
    if not folder.is_dir():
        _first_existing(folder, flag)  # says which part is a file, if one is
        raise CegisError(f"{flag}: no folder {folder}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CegisError(f"{flag}: cannot write in {folder}")
    return out


def output_folder(path: str | os.PathLike[str], flag: str) -> Path:
    """`path` as a folder to write into (made, with its parents, by the caller): nothing in
    the way may be a file, and the first part of it that exists must be writable. Every
    command checks its output folder here before it starts any work."""
    out = _named(path, flag)
    part = _first_existing(out, flag)
    if part is not None and not os.access(part, os.W_OK | os.X_OK):
        raise CegisError(f"{flag}: cannot write in {part}")
    return out


def _named(path: str | os.PathLike[str], flag: str) -> Path:
    if not str(path).strip():
        raise CegisError(f"{flag}: an empty path; name a file or folder")
    if "\x00" in str(path):
        raise CegisError(f"{flag}: {str(path)!r} is not a file name (it holds a NUL character)")
    return Path(path)


def _first_existing(path: Path, flag: str) -> Path | None:
    """The deepest existing part of `path` (itself included), which must be a folder unless it
    is `path` itself being checked as a file by the caller."""
    for part in (path, *path.parents):
        if part.exists():
            if not part.is_dir():
                raise CegisError(f"{flag}: {part} is a file, not a folder")
            return part
    return None


def write_json(path: Path, record: Any) -> None:
    """Write `record` as indented JSON, atomically: a crash leaves the old file or the new one,
    never half of one (NaN and infinities are refused). A path that cannot be written is a
    one-line CegisError, and no temporary file is left behind."""
    text = json.dumps(record, indent=2, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        tmp.replace(path)
    except OSError as error:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise CegisError(f"{path}: cannot write: {error.strerror or error}") from None


class FolderLock:
    """This process's exclusive hold on a run folder, so that two commands never write one run
    at once: `flock` on FOLDER/.lock, which holds the holder's process id. The kernel drops the
    lock when the process ends, however it ends (kill -9 included), so the file a killed
    process leaves behind never blocks the next one."""

    def __init__(self, folder: str | os.PathLike[str]) -> None:
        self.folder = Path(folder)
        self.path = self.folder / LOCK
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock (making the folder); a CegisError names the process that holds it."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            while self._fd is None:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
                    os.close(fd)
                    who = f"process {holder}" if holder.isdigit() else "another process"
                    raise CegisError(f"{self.folder}: run folder in use by {who}") from None
                if _same_file(fd, self.path):
                    os.ftruncate(fd, 0)
                    os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
                    self._fd = fd
                else:  # its holder removed the file as we opened it: lock the new one
                    os.close(fd)
        except OSError as error:
            raise CegisError(f"{self.folder}: cannot lock: {error.strerror or error}") from None
        return self

    def release(self) -> None:
        """Drop the lock and its file (the file first, while the lock still holds)."""
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            self.path.unlink()
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def _same_file(fd: int, path: Path) -> bool:
    try:
        return os.fstat(fd).st_ino == os.stat(path).st_ino
    except FileNotFoundError:
        return False
