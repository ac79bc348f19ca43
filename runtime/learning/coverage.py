"""How much of a run's perception lies inside the learned h_M (the paper's Eq. 3 on any data).

On the training traces every point is inside by construction; on traces not used for fitting the
fraction inside says whether more data would change the model. `held_out` measures it without a
fresh campaign: k-fold cross-validation over whole traces (the points of one trace are not
independent, so a trace is held out whole).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from cegis.diagnostics import CegisError
from cegis.runtime.learning.data import modelled, point_sets
from cegis.runtime.scenario import Scenario
from cegis.runtime.surrogate.error_model import ErrorModel
from cegis.runtime.trace import Trace


def check_matches(model: ErrorModel, scenario: Scenario) -> None:
    """A CegisError unless the model has exactly the scenario's `E(...)` outputs and inputs."""
    wanted = {r.output: tuple(r.error_inputs or ()) for r in modelled(scenario)}
    have = {name: m.inputs for name, m in model.outputs.items()}
    if wanted != have:
        shown = lambda table: ", ".join(  # noqa: E731
            f"{o}({', '.join(i)})" for o, i in table.items()
        )
        raise CegisError(
            f"the error model is for {shown(have) or 'no output'}, but scenario "
            f"{scenario.name} learns {shown(wanted) or 'no output'}"
        )


def coverage(
    model: ErrorModel,
    scenario: Scenario,
    traces: Sequence[Trace],
    region: str = "safe",
    labels: Sequence[str] | None = None,
) -> dict[str, tuple[int, int]]:
    """output -> (points inside h_M, points) over `traces` in `region` (see `data.points`)."""
    check_matches(model, scenario)
    sets = point_sets(scenario, traces, region, labels)
    return {
        name: (int(model.outputs[name].contains(s.X, s.e).sum()), len(s))
        for name, s in sets.items()
    }


def held_out(
    fit: Callable[[Sequence[Trace]], ErrorModel],
    scenario: Scenario,
    traces: Sequence[Trace],
    folds: int = 5,
    region: str = "safe",
    seed: int = 0,
) -> dict[str, tuple[int, int]]:
    """output -> (held-out points inside h_M, held-out points): the traces split at random
    (from `seed`) into `folds` groups, each group's points checked against the model `fit`
    learns from the other groups. Fewer than 2 traces: (0, 0)."""
    folds = min(folds, len(traces))
    totals = {r.output: [0, 0] for r in modelled(scenario)}
    if folds < 2:
        return {name: (0, 0) for name in totals}
    group = np.random.default_rng(seed).permutation(len(traces)) % folds
    for f in range(folds):
        train = [t for t, g in zip(traces, group, strict=True) if g != f]
        test = [t for t, g in zip(traces, group, strict=True) if g == f]
        for name, (inside, n) in coverage(fit(train), scenario, test, region).items():
            totals[name][0] += inside
            totals[name][1] += n
    return {name: (inside, n) for name, (inside, n) in totals.items()}
