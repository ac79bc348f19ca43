"""Read a trace from CSV for `cegis monitor`: a header of column names, one row per sample.

A column named `time` (or `t`) holds the sample times in seconds; every other column is a signal.
Numbers are plain decimals, `inf` and `-inf` allowed; blank lines are skipped. Every error is a
Diagnostic at its line and column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cegis.diagnostics import CegisError, Diagnostic, Severity
from cegis.files import MAX_TRACE_BYTES, NotText, read_text

TIME_COLUMNS = ("time", "t")


@dataclass(frozen=True)
class CsvTrace:
    """A CSV trace: its signals by column name, the time column (None if absent), the line
    number of each sample and of the header, and each header name's (start, end) columns."""

    path: str
    columns: dict[str, np.ndarray]
    time: np.ndarray | None
    lines: tuple[int, ...]
    header_line: int
    header: dict[str, tuple[int, int]]

    @property
    def length(self) -> int:
        return len(self.lines)


def error(path: str, line: int, start: int, end: int, code: str, message: str) -> CegisError:
    """A CegisError carrying one Diagnostic at line `line`, columns start..end (exclusive)."""
    diagnostic = Diagnostic(
        path, line, start, line, max(end, start + 1), Severity.ERROR, code, message
    )
    return CegisError(message, [diagnostic])


def _fields(line: str) -> list[tuple[str, int, int]]:
    """The comma-separated fields of `line`, stripped, with their 1-based (start, end) columns."""
    out, start = [], 0
    for raw in line.split(","):
        stripped = raw.strip()
        lead = len(raw) - len(raw.lstrip())
        out.append((stripped, start + lead + 1, start + lead + 1 + len(stripped)))
        start += len(raw) + 1
    return out


def read_csv_trace(path: str | Path) -> CsvTrace:
    """Parse the CSV file at `path`; a CegisError with the line of the first problem otherwise."""
    name = str(path)
    try:
        text = read_text(path, MAX_TRACE_BYTES)
    except NotText:
        raise CegisError(f"{name}: not a text (UTF-8) file") from None
    lines = [(k, line) for k, line in enumerate(text.splitlines(), start=1) if line.strip()]
    if not lines:
        raise error(name, 1, 1, 1, "E701", "empty file: expected a header of column names")
    header_line, header = lines[0]
    names: list[str] = []
    spans: dict[str, tuple[int, int]] = {}
    for field, start, end in _fields(header):
        field = field.strip('"').strip()
        if not field:
            raise error(name, header_line, start, end, "E702", "empty column name in the header")
        if field in spans:
            raise error(name, header_line, start, end, "E702", f"column {field!r} appears twice")
        names.append(field)
        spans[field] = (start, end)
    rows = lines[1:]
    if not rows:
        raise error(name, header_line, 1, len(header) + 1, "E701", "no data rows after the header")
    values = np.empty((len(rows), len(names)))
    for r, (k, line) in enumerate(rows):
        fields = _fields(line)
        if len(fields) != len(names):
            raise error(
                name,
                k,
                1,
                len(line) + 1,
                "E703",
                f"{len(fields)} fields, but the header has {len(names)} columns",
            )
        for c, (field, start, end) in enumerate(fields):
            try:
                number = float(field)
            except ValueError:
                raise error(
                    name,
                    k,
                    start,
                    end,
                    "E704",
                    f"{field!r} is not a number (column {names[c]!r})",
                ) from None
            if math.isnan(number):
                raise error(name, k, start, end, "E704", f"NaN in column {names[c]!r}")
            values[r, c] = number
    time_name = next((t for t in TIME_COLUMNS if t in spans), None)
    columns = {n: values[:, c].copy() for c, n in enumerate(names) if n != time_name}
    time = values[:, names.index(time_name)].copy() if time_name else None
    return CsvTrace(name, columns, time, tuple(k for k, _ in rows), header_line, spans)


def sampling_period(trace: CsvTrace, tolerance: float = 0.01) -> float:
    """dt from the time column: the mean step. Every step must be within `tolerance` (relative)
    of the median step, so times printed with few decimals pass and a gap or a jitter does not."""
    if trace.time is None:
        raise CegisError(
            f"{trace.path}: no time column ({' or '.join(TIME_COLUMNS)}): give the sampling "
            "period with --dt"
        )
    if trace.length < 2:
        raise CegisError(f"{trace.path}: one sample gives no time step: give --dt")
    time = trace.time
    if not np.all(np.isfinite(time)):
        k = int(np.flatnonzero(~np.isfinite(time))[0])
        raise error(trace.path, trace.lines[k], 1, 2, "E705", "the time is not finite")
    steps = np.diff(time)
    typical = float(np.median(steps))
    off = np.flatnonzero((steps <= 0) | (np.abs(steps - typical) > tolerance * abs(typical)))
    if len(off):
        k = int(off[0])
        raise error(
            trace.path,
            trace.lines[k + 1],
            1,
            2,
            "E705",
            f"time step {steps[k]:g} s here, but {typical:g} s elsewhere: the samples must be "
            "uniform in time (resample, or give --dt)",
        )
    return float((time[-1] - time[0]) / (trace.length - 1))
