"""The campaign store: SQLite in WAL mode at OUT/store.sqlite, written by the driver alone.

One transaction per finished sample (its parameters, robustness per spec, status, and the trace
if it is a counterexample), so a campaign killed at any moment loses at most the samples still
running. The run's config is stored too, so a resumed campaign can refuse a different one.
Readers (the surrogate-learning step, analysis) use `samples()` and `counterexamples()`.
"""

from __future__ import annotations

import json
import math
import sqlite3
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.scenario import Value
from cegis.runtime.trace import Trace

_SCHEMA = """
CREATE TABLE IF NOT EXISTS config (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS samples (
    idx INTEGER PRIMARY KEY,
    params TEXT NOT NULL,
    status TEXT NOT NULL,
    error TEXT,
    attempts INTEGER NOT NULL,
    duration REAL NOT NULL,
    violated INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS robustness (
    idx INTEGER NOT NULL REFERENCES samples(idx),
    spec TEXT NOT NULL,
    value REAL,
    PRIMARY KEY (idx, spec)
);
CREATE TABLE IF NOT EXISTS traces (
    idx INTEGER PRIMARY KEY REFERENCES samples(idx),
    trace TEXT NOT NULL
);
"""


@dataclass
class Sample:
    """One evaluated sample: parameters in SI, robustness by spec (empty when it failed)."""

    index: int
    params: dict[str, Value]
    robustness: dict[str, float] = field(default_factory=dict)
    status: str = "ok"
    error: str | None = None
    attempts: int = 1
    duration: float = 0.0

    @property
    def violated(self) -> bool:
        """A counterexample: some spec's robustness is negative."""
        return self.status == "ok" and any(r < 0 for r in self.robustness.values())

    @property
    def violated_specs(self) -> list[str]:
        return [s for s, r in self.robustness.items() if r < 0]


STORE = "store.sqlite"  # its file name in a campaign's run folder


class Store:
    """A campaign's SQLite store."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():  # SQLite would block on a pipe
            raise CegisError(f"{self.path}: not a campaign store (not a regular file)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as error:
            raise CegisError(f"{self.path}: not a campaign store ({error})") from None

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # config
    def config(self) -> dict[str, Any] | None:
        row = self._db.execute("SELECT value FROM config WHERE key = 'run'").fetchone()
        return None if row is None else json.loads(row[0])

    def set_config(self, config: Mapping[str, Any]) -> None:
        with self._db:
            self._db.execute("BEGIN")
            self._db.execute(
                "INSERT OR REPLACE INTO config VALUES ('run', ?)", (json.dumps(config),)
            )

    # samples
    def record(self, sample: Sample, trace: Trace | None = None) -> None:
        """Store one finished sample (and its trace, for a counterexample) atomically."""
        with self._db:
            self._db.execute("BEGIN")
            self._db.execute(
                "INSERT OR REPLACE INTO samples VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    sample.index,
                    json.dumps(sample.params),
                    sample.status,
                    sample.error,
                    sample.attempts,
                    sample.duration,
                    int(sample.violated),
                ),
            )
            self._db.executemany(
                "INSERT OR REPLACE INTO robustness VALUES (?, ?, ?)",
                [(sample.index, spec, _real(v)) for spec, v in sample.robustness.items()],
            )
            if trace is not None:
                self._db.execute(
                    "INSERT OR REPLACE INTO traces VALUES (?, ?)",
                    (sample.index, json.dumps(trace.to_json())),
                )

    def samples(self) -> list[Sample]:
        """Every stored sample, by index."""
        robustness: dict[int, dict[str, float]] = {}
        for idx, spec, value in self._db.execute(
            "SELECT idx, spec, value FROM robustness ORDER BY idx, spec"
        ):
            robustness.setdefault(idx, {})[spec] = math.nan if value is None else float(value)
        return [
            Sample(idx, json.loads(params), robustness.get(idx, {}), status, error, attempts, dur)
            for idx, params, status, error, attempts, dur in self._db.execute(
                "SELECT idx, params, status, error, attempts, duration FROM samples ORDER BY idx"
            )
        ]

    def counterexamples(self) -> list[Trace]:
        """The traces of every counterexample, by sample index."""
        return [
            Trace.from_json(json.loads(text))
            for (text,) in self._db.execute("SELECT trace FROM traces ORDER BY idx")
        ]

    def trace(self, index: int) -> Trace | None:
        row = self._db.execute("SELECT trace FROM traces WHERE idx = ?", (index,)).fetchone()
        return None if row is None else Trace.from_json(json.loads(row[0]))


def _real(value: float) -> float | None:
    return None if math.isnan(value) else float(value)
