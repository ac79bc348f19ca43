"""The shipped scenarios as text for a test to edit and write anywhere: the import of specs/
made absolute, and small-world replacements."""

from __future__ import annotations

import re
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


def with_setting_lines(text: str, **lines: str) -> str:
    """TEXT with each settings line `KEY ...` (falsify, synthesize, learn, certify) replaced by
    `KEY VALUE` for each KEY=VALUE given (each line must occur)."""
    for key, value in lines.items():
        text, count = re.subn(rf"^{key} .*$", f"{key} {value}", text, flags=re.M)
        assert count == 1, key
    return text


#: The loop's settings cut to a few samples and steps: a check runs in seconds per iteration.
TINY_LOOP = {
    "falsify": "sampler random, budget 2, seed 0",
    "synthesize": (
        "select inner, restarts 2, steps 5, iterations 1, attack 8, attack_steps 1, checks 50, "
        "seed 0"
    ),
    "certify": "n 2, confidence 0.9",
}
