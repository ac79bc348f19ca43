"""The run folder of `cegis check`: one config, one folder per iteration, atomic JSON files.

    DIR/check.json            what defines the run (a resume must match it)
    DIR/iter-01/synthesis.json  the synthesizer's record for iteration 1
    DIR/iter-01/falsify/      the campaign's run folder (store.sqlite, samples.csv, ...)
    DIR/iter-01/model.json    the perception model learned from every counterexample so far
    DIR/iter-01/iteration.json  the iteration's summary, written last: the iteration is done
    DIR/result.json           the verdict, written when the loop ends

Every file is written whole or not at all (a temporary file renamed into place), so a run killed
at any moment resumes from the last file that exists. While a process works in the folder it
holds DIR/.lock (cegis.files.FolderLock): a second process is refused, a killed one's file is not
a lock.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.files import LOCK, write_json

CONFIG = "check.json"
RESULT = "result.json"


def read_json(path: Path) -> Any | None:
    """The JSON in `path`, or None when the file does not exist."""
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise CegisError(f"{path}: not a cegis run file ({error})") from None


class RunDir:
    """Paths and the resume rule of one check run."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def iteration(self, k: int) -> Path:
        return self.root / f"iter-{k:02d}"

    def prepare(self, config: dict[str, Any], resume: bool) -> None:
        """Record `config` in a new run folder, or check it against the stored one on resume."""
        stored = read_json(self.root / CONFIG)
        if stored is None:
            if resume:
                raise CegisError(f"{self.root}: no check run to resume (no {CONFIG})")
            if not self.empty():
                raise CegisError(
                    f"{self.root} already exists and is not empty; choose another --out"
                )
            write_json(self.root / CONFIG, config)
            return
        if not resume:
            raise CegisError(
                f"{self.root} already holds a check run; pass --resume to continue it "
                "or choose another --out"
            )
        if stored != config:
            keys = sorted(k for k in set(stored) | set(config) if stored.get(k) != config.get(k))
            raise CegisError(
                f"{self.root}: cannot resume, the stored run differs in {', '.join(keys)}"
                + _changed_files(stored.get("inputs"), config.get("inputs"))
            )

    def empty(self) -> bool:
        """Whether the folder holds nothing but its lock (or does not exist)."""
        return not self.root.exists() or all(p.name == LOCK for p in self.root.iterdir())

    def clear(self, keep_root: bool) -> None:
        """Remove what a run that stored nothing wrote: the whole folder, or (when the user
        named an existing empty folder) everything in it."""
        if not keep_root:
            shutil.rmtree(self.root, ignore_errors=True)
            return
        for part in self.root.iterdir():
            if part.is_dir() and not part.is_symlink():
                shutil.rmtree(part, ignore_errors=True)
            else:
                part.unlink(missing_ok=True)


def _changed_files(stored: Any, now: Any) -> str:
    """Words naming the inputs (by their names in check.json) that differ between two
    input-digest records; "" when none does."""
    if not isinstance(stored, dict) or not isinstance(now, dict):
        return ""
    changed = sorted(k for k in set(stored) | set(now) if stored.get(k) != now.get(k))
    return f" (changed since it started: {', '.join(changed)})" if changed else ""


def model_regions(record: dict[str, Any]) -> int | str:
    """Clusters and miss regions of an iteration record's learned model ("-" without one)."""
    model = record.get("model")
    if not model:
        return "-"
    return sum(o["clusters"] + o["miss_regions"] for o in model["outputs"].values())
