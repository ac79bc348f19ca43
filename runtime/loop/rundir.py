"""The run folder of `cegis check`: one config, one folder per iteration, atomic JSON files.

    DIR/check.json            what defines the run (a resume must match it)
    DIR/iter-01/synthesis.json  the synthesizer's record for iteration 1
    DIR/iter-01/falsify/      the campaign's run folder (store.sqlite, samples.csv, ...)
    DIR/iter-01/worst_trace.json  a campaign without counterexamples: its lowest-robustness trace
    DIR/iter-01/model.json    the perception model learned from every counterexample so far
    DIR/iter-01/iteration.json  the iteration's summary, written last: the iteration is done
    DIR/certificate/          a success's certificate (certificate.json, one campaign folder
                              per controller)
    DIR/result.json           the verdict, written when the loop ends
    DIR/report.html, DIR/plots/  the report (named in cegis.runtime.report.html)

The loop and the report reach these files through RunDir.

Every file is written whole or not at all (a temporary file renamed into place), so a run killed
at any moment resumes from the last file that exists.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.files import write_json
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


def read_result(root: Path) -> dict[str, Any]:
    """DIR/result.json of a finished check run; a CegisError when there is none."""
    result = read_json(root / RESULT)
    if result is None:
        raise CegisError(f"{root}: no {RESULT} (not a finished cegis check run)")
    return result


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

    @property
    def certificate(self) -> Path:
        """A success's certificate: certificate.json and one campaign folder per controller."""
        return self.root / "certificate"

    def relative(self, path: Path) -> str:
        """`path` as the records name it: relative to the run folder."""
        return str(path.relative_to(self.root))

    def prepare(self, config: dict[str, Any], resume: bool) -> None:
        """Record `config` in a new run folder, or check it against the stored one on resume."""
        stored = read_json(self.root / CONFIG)
        if stored is None:
            if resume:
                raise CegisError(f"{self.root}: no check run to resume (no {CONFIG})")
            if self.root.exists() and any(self.root.iterdir()):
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
            )
