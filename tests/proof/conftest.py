"""Puts this folder and tests/synthesis on sys.path (the proof tests use the toy scenario)."""

import sys
from pathlib import Path

HERE = Path(__file__).parent
for folder in (HERE, HERE.parent / "synthesis"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
