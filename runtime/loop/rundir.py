"""The run folder of `cegis check`: one config, one folder per iteration, atomic JSON files.

    DIR/check.json            what defines the run (a resume must match it)
    DIR/iter-01/synthesis.json  the synthesizer's record for iteration 1
    DIR/iter-01/falsify/      the campaign's run folder (store.sqlite, samples.csv, ...)
    DIR/iter-01/worst_trace.json  a campaign without counterexamples: its lowest-robustness trace
    DIR/iter-01/certificate/  a campaign that found nothing: the certificate of p (certificate.json,
                              one campaign folder per controller); its violations are the
                              iteration's counterexamples
    DIR/iter-01/model.json    the perception model learned from every counterexample so far
    DIR/iter-01/iteration.json  the iteration's summary, written last: the iteration is done
    DIR/result.json           the verdict, written when the loop ends
    DIR/report.html, DIR/plots/  the report (named in cegis.runtime.report.html)

The loop and the report reach these files through RunDir.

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
from cegis.runtime.falsify.store import STORE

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


#: The fields of result.json a reader relies on, and their types.
_RESULT_FIELDS: dict[str, type] = {
    "name": str,
    "scenario": str,
    "scenario_sha256": str,
    "status": str,
    "reason": str,
    "seed": int,
    "max_iterations": int,
    "controller": dict,
    "controller_units": dict,
    "iterations": list,
    "simulations": int,
    "counterexamples": int,
}
_ITERATION_FIELDS: dict[str, type] = {"iteration": int, "controller": dict, "synthesis": dict}


def read_result(root: Path) -> dict[str, Any]:
    """DIR/result.json, checked to be a finished check run's record: a file of another shape
    is a one-line CegisError saying which field is wrong."""
    path = root / RESULT
    result = read_json(path)
    if result is None:
        raise CegisError(f"{root}: no {RESULT} (not a finished cegis check run)")
    if not isinstance(result, dict) or result.get("format") != "cegis-check":
        raise CegisError(f'{path}: not a cegis check result (no "format": "cegis-check")')
    for key, kind in _RESULT_FIELDS.items():
        if not isinstance(result.get(key), kind):
            raise CegisError(f"{path}: not a cegis check result ({key!r} missing or wrong)")
    for k, it in enumerate(result["iterations"], 1):
        if not isinstance(it, dict) or any(
            not isinstance(it.get(key), kind) for key, kind in _ITERATION_FIELDS.items()
        ):
            raise CegisError(f"{path}: iteration {k} is not an iteration record")
    return result


def scenario_path(root: Path, result: dict[str, Any] | None = None) -> Path:
    """The .scn file a run was made with: where result.json records it (an absolute path), or
    where it lies relative to the run folder (a folder moved or copied with its scenario)."""
    result = result or read_result(root)
    recorded = Path(result["scenario"])
    beside = result.get("scenario_from_run")
    for source in (recorded, root / beside if isinstance(beside, str) else None):
        if source is not None and source.is_file():
            return source
    raise CegisError(f"{recorded}: the run's scenario file is gone (pass --scenario)")


class RunDir:
    """Paths and the resume rule of one check run."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    @property
    def result(self) -> Path:
        return self.root / RESULT

    def iteration(self, k: int) -> Path:
        return self.root / f"iter-{k:02d}"

    def synthesis(self, k: int) -> Path:
        return self.iteration(k) / "synthesis.json"

    def campaign(self, k: int) -> Path:
        """The run folder of iteration k's falsification campaign."""
        return self.iteration(k) / "falsify"

    def store(self, k: int) -> Path:
        return self.campaign(k) / STORE

    def worst_trace(self, k: int) -> Path:
        return self.iteration(k) / "worst_trace.json"

    def model(self, k: int) -> Path:
        return self.iteration(k) / "model.json"

    def summary(self, k: int) -> Path:
        """iteration.json: written last, so its presence says iteration k is done."""
        return self.iteration(k) / "iteration.json"

    def certificate(self, k: int) -> Path:
        """Iteration k's certificate: certificate.json and one campaign folder per controller."""
        return self.iteration(k) / "certificate"

    def relative(self, path: Path) -> str:
        """`path` as the records name it: relative to the run folder."""
        return str(path.relative_to(self.root))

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
