"""The files a run of a scenario reads, and their digests: what identifies a run's inputs.

A resume, a learned model and a report compare them, so that a run never mixes two versions of
a spec, a scenario or a perception module's weights.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from cegis.files import MAX_TRACE_BYTES, FileError, read_bytes
from cegis.runtime.registry import registry
from cegis.runtime.scenario import Scenario


def input_digests(scenario: Scenario) -> dict[str, str | None]:
    """The sha256 of every file a run of `scenario` reads, by name: the .scn file (its file
    name) and the .mtl files it imports (paths relative to the .scn file's folder, so that a
    project moved or copied whole keeps its names), and the data files of the perception
    modules it binds ("package:path", e.g. the cone detector's weights); None for a file that
    cannot be read. What defines a run's inputs: a resume, a model or a report checks them."""
    return {name: _sha256(file) for name, (file, _) in _input_files(scenario).items()}


def changed_inputs(
    scenario: Scenario, inputs: Mapping[str, str | None] | None, sha256: str | None = None
) -> list[str]:
    """The files whose content differs from the recorded `inputs` (a file added or no longer
    read counts), as paths (or "package:path"). A record of an earlier cegis, without
    `inputs`, is compared by the .scn file's `sha256` alone."""
    source = Path(scenario.source).resolve()
    if not isinstance(inputs, Mapping):
        same = sha256 is not None and sha256 == scenario_sha256(scenario)
        return [] if same else [str(source)]
    files = _input_files(scenario)
    now = {name: _sha256(file) for name, (file, _) in files.items()}
    changed = sorted(n for n in set(now) | set(inputs) if now.get(n) != inputs.get(n))
    return [files[n][1] if n in files else os.path.normpath(source.parent / n) for n in changed]


def _input_files(scenario: Scenario) -> dict[str, tuple[Any, str]]:
    """Name -> (the file or package resource, how a message shows it) of every input."""
    from importlib import resources

    source = Path(scenario.source).resolve()
    files: dict[str, tuple[Any, str]] = {source.name: (source, str(source))}
    for path in scenario.imports:
        full = Path(path).resolve()
        files[os.path.relpath(full, source.parent)] = (full, str(full))
    modules = registry().perception
    for binding in scenario.perception:
        info = modules.get(binding.module)
        for name in info.data if info else ():
            package, _, relative = name.partition(":")
            files[name] = (resources.files(package).joinpath(relative), name)
    return files


def scenario_sha256(scenario: Scenario) -> str | None:
    """The sha256 of the .scn file itself (None if it cannot be read)."""
    return _sha256(Path(scenario.source))


def _sha256(path: Any) -> str | None:
    """The sha256 of a file's bytes, through the one reader's size limit for a data file."""
    try:
        if isinstance(path, Path):
            return hashlib.sha256(read_bytes(path, MAX_TRACE_BYTES)).hexdigest()
        return hashlib.sha256(path.read_bytes()).hexdigest()  # a package resource
    except (FileError, OSError):
        return None
