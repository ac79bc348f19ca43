"""The shipped scenarios as text for a test to edit and write anywhere: the import of specs/
made absolute, and small-world replacements."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: A lane scenario cut to 1 s with a 64x48 camera (same world, detector and controller).
SMALL_LANE = {
    "terminate after 4 s": "terminate after 1 s",
    "perception lane_camera -> d_hat ": (
        "perception lane_camera -> d_hat with width 64, with height 48 "
    ),
}


def shipped_scenario(name: str, replace: Mapping[str, str] | None = None) -> str:
    """scenarios/NAME.scn with `import "../specs/..."` made absolute and each `old: new` of
    `replace` applied (each must occur)."""
    text = (ROOT / "scenarios" / f"{name}.scn").read_text()
    text = text.replace('import "../specs/', f'import "{ROOT / "specs"}/')
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    return text
