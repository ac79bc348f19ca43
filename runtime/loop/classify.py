"""Why a counterexample happened, in terms of the surrogate (beyond the paper: it tells the user
which part of the problem to fix).

Each counterexample of iteration k is judged against what the synthesizer of iteration k assumed
(the perception model it played against, the nominal surrogate dynamics, phi_M):

- `outside_model` (a): its perception left h_M: some perception sample (in the learner's region)
  lies outside the model. Learning from it is what the loop does next.
- `spec_not_modelled` (d): it violates only specs of phi_S that phi_M does not require; the
  surrogate cannot see the failure.
- `synthesis_missed` (b): replayed on the surrogate with its own perception errors, it violates
  phi_M: a trace the synthesizer's attack should have found.
- `dynamics_mismatch` (c): the replay satisfies phi_M though the simulator violates it: the
  surrogate dynamics or alpha do not follow the simulator there (the paper's Assumption 3).

The first that applies, in this order, is the class.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from cegis.runtime.learning.coverage import coverage
from cegis.runtime.mtl.monitor import evaluate_specs
from cegis.runtime.scenario import Scenario
from cegis.runtime.surrogate.error_model import ErrorModel
from cegis.runtime.surrogate.rollout import replay
from cegis.runtime.trace import Trace

OUTSIDE_MODEL = "outside_model"
CLASSES = (OUTSIDE_MODEL, "spec_not_modelled", "synthesis_missed", "dynamics_mismatch")


def classify(
    scenario: Scenario,
    trace: Trace,
    violated: Iterable[str],
    model: ErrorModel,
    controller: Mapping[str, float],
    region: str,
) -> str:
    """The class of one counterexample (`violated`: the phi_S specs it violates)."""
    inside = coverage(model, scenario, [trace], region=region)
    if any(n_in < total for n_in, total in inside.values()):
        return OUTSIDE_MODEL
    modelled = {spec.name for spec in scenario.surrogate.specs}
    if not modelled & set(violated):
        return "spec_not_modelled"
    surrogate = replay(scenario, trace, controller)
    robustness = evaluate_specs(scenario.surrogate.specs, surrogate)
    if min(robustness.values()) < 0:
        return "synthesis_missed"
    return "dynamics_mismatch"


def count(classes: Iterable[str]) -> dict[str, int]:
    """How many counterexamples fall in each class (every class listed)."""
    tally = dict.fromkeys(CLASSES, 0)
    for name in classes:
        tally[name] += 1
    return tally
