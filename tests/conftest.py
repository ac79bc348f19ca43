"""Loads the Hypothesis profile (tests/hypothesis_profiles.py) before any test module, and makes
that module importable from every test folder (pytest runs in importlib mode)."""

import sys
from pathlib import Path

HERE = str(Path(__file__).parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import hypothesis_profiles  # noqa: E402, F401
