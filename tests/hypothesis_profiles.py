"""The Hypothesis profiles of the test suite, chosen by the HYPOTHESIS_PROFILE variable.

- `ci` (the default, what `.ci/run` and a plain `python -m pytest` use): derandomized, so every
  run tries the same examples and CI fails only on a change of the code, never on luck; no
  example database is written.
- `explore`: random examples, `EXPLORE_FACTOR` times as many per test, failures kept in
  .hypothesis/ and tried first next time. Run it now and then to search further:

      HYPOTHESIS_PROFILE=explore python -m pytest -q -m hypothesis

(Hypothesis marks every @given test `hypothesis`; the -m replaces the default `not slow`.)

Tests give their example counts through `examples(n)`, so that `explore` can scale them (an
explicit `max_examples` in `@settings` would win over any profile).
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
EXPLORE_FACTOR = 10

settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "explore",
    derandomize=False,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
if PROFILE not in ("ci", "explore"):
    raise SystemExit(f"HYPOTHESIS_PROFILE must be ci or explore, not {PROFILE!r}")
settings.load_profile(PROFILE)


def examples(n: int) -> int:
    """A test's example count under the active profile."""
    return n * EXPLORE_FACTOR if PROFILE == "explore" else n
