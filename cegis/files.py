"""The files a user names: one reader for every file cegis reads, and the checks of every path
it writes.

Reading: only regular files (a FIFO would hang the reader, /dev/zero would fill the memory),
at most `limit` bytes, opened without blocking; every failure is a one-line `FileError` that
says why without quoting the file's contents. Writing: an output file must not be a directory
or a special file and its folder must exist; an output folder must not be a file; a JSON record
is written whole or not at all (`write_json`).
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError

MAX_SOURCE_BYTES = 1_000_000  # a .scn or .mtl file
MAX_TRACE_BYTES = 100_000_000  # a CSV trace for `cegis monitor`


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
    """`path` as a file to write: its folder must exist and it must not be a folder, a device
    or a pipe (writing to a pipe would block)."""
    out = Path(path)
    if out.is_dir():
        raise CegisError(f"{flag}: {out} is a folder; name a file in it")
    if out.exists() and not out.is_file():
        raise CegisError(f"{flag}: {out} is not a regular file")
    folder = out.resolve().parent
    if not folder.is_dir():
        raise CegisError(f"{flag}: no folder {folder}")
    if not os.access(folder, os.W_OK):
        raise CegisError(f"{flag}: cannot write in {folder}")
    return out


def output_folder(path: str | os.PathLike[str], flag: str) -> Path:
    """`path` as a folder to write into (made, with its parents, by the caller): nothing in
    the way may be a file."""
    out = Path(path)
    for part in (out, *out.parents):
        if part.exists():
            if not part.is_dir():
                raise CegisError(f"{flag}: {part} is a file, not a folder")
            if not os.access(part, os.W_OK | os.X_OK):
                raise CegisError(f"{flag}: cannot write in {part}")
            break
    return out


def write_json(path: Path, record: Any) -> None:
    """Write `record` as indented JSON, atomically: a crash leaves the old file or the new one,
    never half of one (NaN and infinities are refused)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as handle:
        handle.write(json.dumps(record, indent=2, allow_nan=False) + "\n")
        handle.flush()
        os.fsync(handle.fileno())
    tmp.replace(path)
