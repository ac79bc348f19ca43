"""The server's stdin and stdout: input that is not UTF-8 repaired, stdout kept for the protocol."""

from __future__ import annotations

import os
import sys
from typing import BinaryIO


class RepairingReader:
    """A binary stream whose reads that are not UTF-8 come back with the bad bytes as U+FFFD.

    pygls drops a message whose body is not UTF-8; repaired, a document sent in another
    encoding still opens, and the checker points at the replacement characters.
    """

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream

    def readline(self) -> bytes:
        return self.stream.readline()

    def read(self, size: int = -1) -> bytes:
        data = self.stream.read(size)
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            return data.decode("utf-8", errors="replace").encode("utf-8")
        return data


def protocol_stdout() -> BinaryIO:
    """The process's stdout for the protocol alone; file descriptor 1 then goes to stderr.

    A stray write to stdout (a plugin's print, a C library such as pybullet announcing itself)
    would corrupt the message stream; this way it lands in the editor's log instead.
    """
    sys.stdout.flush()
    stream = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    return stream
