"""Robust controller synthesis on the surrogate (the paper's Section IV-A, docs/synthesis.md).

An inner CEGIS: gradient-based search with random restarts, then a derivative-free polish,
optimises p against a finite set of scenarios; the attack looks for each candidate's worst
scenario; the worst found join the set; repeat until no attack finds a scenario its candidate's
set did not know (or the budget ends).
A declared rule then picks one p among the candidates the attack judged, a soundness check on
fresh scenarios (their own seed) confirms it, and every reported robustness is exact.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch

from cegis.diagnostics import CegisError
from cegis.runtime.scenario import Scenario, SynthesizeSettings
from cegis.runtime.settings import check_fields
from cegis.runtime.surrogate.error_model import ErrorModel
from cegis.runtime.synthesis import closed_loop
from cegis.runtime.synthesis.attack import Attack, Found, judge, merge, pairs
from cegis.runtime.synthesis.optimize import Rule, polish, refine, screen
from cegis.runtime.synthesis.problem import Problem, compile_problem
from cegis.runtime.synthesis.result import SynthesisResult, describe
from cegis.runtime.synthesis.scenarios import Scenarios, random, structured

#: Progress callback: (phase, done, total, best robustness so far).
Progress = Callable[[str, int, int, float], None]

#: The scenario counts of a `select inner` record that add up its passes (`kept` is the set of
#: the chosen pass).
SPENT = ("attacked", "checked")

#: A scenario is new to a candidate when the attack goes below its set's value by this much.
NEW = 1e-9


@dataclass
class _Candidate:
    """A restart's p (in the unit cube of the controller box) once attacked, and the worst
    found against it: on the scenario set, by the attack, by the soundness check."""

    unit: np.ndarray
    found: Found

    @property
    def worst(self) -> float:
        return float(self.found.overall[0])


def synthesize(
    scenario: Scenario,
    model: ErrorModel | None,
    controller: Mapping[str, float],
    settings: SynthesizeSettings | None = None,
    seed: int | None = None,
    progress: Progress | None = None,
) -> SynthesisResult:
    """Controller parameters p (SI) for which every closed loop of the surrogate the attack can
    find satisfies phi_M with robustness at least the margin; `controller` is the current one
    (the `nearest` rule's reference and the first restart). Failure reports the best p found."""
    settings = settings or scenario.synthesize
    with _one_thread():
        if settings.select == "inner":
            return _inner(scenario, model, controller, settings, seed, progress)
        return _synthesize(scenario, model, controller, settings, seed, progress)


def _inner(
    scenario: Scenario,
    model: ErrorModel | None,
    controller: Mapping[str, float],
    settings: SynthesizeSettings,
    seed: int | None,
    progress: Progress | None,
) -> SynthesisResult:
    """`select inner`: the current controller if its worst case reaches the margin (`nearest`
    keeps it); otherwise the p nearest it whose worst case reaches `depth` times the most
    robust worst case the search finds (`robust`), so that a controller that must move lands
    inside the feasible set, not on its edge, where the surrogate's agreement with the
    simulator is thinnest. When the robust pass fails, the first pass's controller, if it
    passed its soundness check, is kept: a failed search for the most robust p is no proof
    that none is feasible. Time, inner iterations and scenario counts are those of every pass."""
    passes: list[SynthesisResult] = []

    def run(select: str, margin: float) -> SynthesisResult:
        changed = dataclasses.replace(settings, select=select, margin=margin)
        passes.append(_synthesize(scenario, model, controller, changed, seed, progress))
        return passes[-1]

    def chosen(result: SynthesisResult, most_robust: float | None) -> SynthesisResult:
        return _as_inner(result, settings, most_robust, passes)

    kept = run("nearest", settings.margin)
    current = _si(scenario, controller)
    if kept.success and all(math.isclose(kept.controller[k], v) for k, v in current.items()):
        return chosen(kept, None)
    robust = run("robust", settings.margin)
    if not robust.success and kept.success:
        # The first pass's controller passed its soundness check at the declared margin; the
        # robust pass's failure to verify a better one does not make it unsafe.
        why = f"{kept.reason}; the robust pass verified none ({robust.reason})"
        return chosen(dataclasses.replace(kept, reason=why), None)
    if not robust.success:
        return chosen(robust, robust.robustness)
    inner = run("nearest", max(settings.margin, settings.depth * robust.robustness))
    return chosen(inner if inner.success else robust, robust.robustness)


def _si(scenario: Scenario, controller: Mapping[str, float]) -> dict[str, float]:
    """The current controller (SI), the template's initial values where not given."""
    return {**scenario.controller.initial(), **controller}


def _as_inner(
    result: SynthesisResult,
    settings: SynthesizeSettings,
    most_robust: float | None,
    passes: list[SynthesisResult],
) -> SynthesisResult:
    """The record of the chosen pass of `select inner`, its objective saying how the margin was
    set, its costs those of all `passes`."""
    objective = {
        **result.objective,
        "select": "inner",
        "depth": settings.depth,
        "declared_margin": settings.margin,
        "most_robust": most_robust,
        "passes": len(passes),
    }
    counts = {**result.scenarios, **{k: sum(p.scenarios[k] for p in passes) for k in SPENT}}
    return dataclasses.replace(
        result,
        objective=objective,
        inner_iterations=sum(p.inner_iterations for p in passes),
        scenarios=counts,
        time_s=sum(p.time_s for p in passes),
    )


@contextmanager
def _one_thread() -> Iterator[None]:
    """torch on one thread: its operations here are small and many, and a second thread only
    adds synchronisation (measured: twice as slow on two cores)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _synthesize(
    scenario: Scenario,
    model: ErrorModel | None,
    controller: Mapping[str, float],
    settings: SynthesizeSettings | None,
    seed: int | None,
    progress: Progress | None,
) -> SynthesisResult:
    started = time.monotonic()
    settings = settings or scenario.synthesize
    check_fields(settings, lambda name: f"synthesize {name}")
    seed = settings.seed if seed is None else seed
    if not isinstance(seed, int) or seed < 0:
        raise CegisError(f"the synthesis seed must be a whole number >= 0, not {seed!r}")
    problem = compile_problem(scenario, model, settings)
    current = _current(problem, controller)
    search_seq, attack_seq, check_seq = np.random.SeedSequence(seed).spawn(3)
    rng = np.random.default_rng(search_seq)
    attack_rng = np.random.default_rng(attack_seq)
    check_rng = np.random.default_rng(check_seq)
    attack = Attack(problem, rng, closed_loop.GRADIENT_SUBSTEPS)
    report = progress or (lambda *_: None)
    rule = Rule(problem, current)

    kept = Scenarios.concat([attack.structured, random(problem, 32, rng, "random (search)")])
    units = screen(problem, rule, current, kept, rng)
    archive: list[_Candidate] = []
    iterations = checked = attacked = 0
    verdict: str | None = None
    for iterations in range(1, settings.iterations + 1):
        verdict = None
        units, judged, rho = _candidates(problem, rule, units, kept)
        on_set = judge(rho, kept)
        found = attack(problem.to_box(judged), attack_rng)
        attacked += found.tried
        first = len(archive)
        archive += [
            _Candidate(judged[r].copy(), merge(on_set.row(r), found.row(r)))
            for r in range(len(judged))
        ]
        new = [r for r in range(len(judged)) if found.overall[r] < on_set.overall[r] - NEW]
        if new:
            kept = Scenarios.concat([kept, found.worst.take(new)])
        chosen = _select(rule, archive)
        best = archive[chosen]
        report("search", iterations, settings.iterations, best.worst)
        if chosen - first in new:
            continue  # the set did not know the chosen candidate's worst case yet
        if best.worst < settings.margin:
            verdict = "margin"
            break
        fresh = Scenarios.concat(
            [attack.structured, random(problem, settings.checks, check_rng, "check")]
        )
        check = judge(pairs(problem, problem.to_box(best.unit[None]), fresh), fresh)
        checked += len(fresh)
        report("check", iterations, settings.iterations, float(check.overall[0]))
        best.found = merge(best.found, check)
        verdict = "success" if best.worst >= settings.margin else "check"
        if verdict == "success":
            break
        kept = Scenarios.concat([kept, check.worst])
    if verdict != "success":
        best = archive[_select(rule, archive)]
    return _result(
        problem,
        rule,
        best,
        verdict,
        iterations,
        {"kept": len(kept), "attacked": attacked, "checked": checked},
        seed,
        time.monotonic() - started,
        archive,
    )


def _candidates(
    problem: Problem, rule: Rule, units: np.ndarray, kept: Scenarios
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The restarts refined by the LP, then polished: the polished ones (the next iteration's
    starts), the candidates to attack (the polished ones, and the LP's where the polish moved
    them: a point polished to the edge of the set's feasible region may fall to the attack
    where the LP's had slack) and the candidates' exact robustness [R', N, K] on `kept`."""
    refined, refined_rho = refine(problem, rule, units, kept)
    polished, rho = polish(problem, rule, refined, refined_rho, kept)
    moved = np.flatnonzero((polished != refined).any(-1))
    judged = np.vstack([polished, refined[moved]])
    return polished, judged, np.concatenate([rho, refined_rho[moved]])


def _current(problem: Problem, controller: Mapping[str, float]) -> np.ndarray:
    values = {p.name: p.initial for p in problem.controller}
    for name, value in controller.items():
        if name not in values:
            known = ", ".join(values)
            raise CegisError(
                f"controller {problem.scenario.controller.name} has no {name!r} ({known})"
            )
        values[name] = float(value)
    return np.array([p.check(values[p.name]) for p in problem.controller])


def _select(rule: Rule, archive: list[_Candidate]) -> int:
    """The index of the candidate the rule picks among those the attack judged."""
    units = np.array([c.unit for c in archive])
    worst = np.array([c.worst for c in archive])
    return int(np.argmax(rule.merit(units, worst)))


def _result(
    problem: Problem,
    rule: Rule,
    best: _Candidate,
    verdict: str | None,
    iterations: int,
    counts: dict[str, int],
    seed: int,
    elapsed: float,
    archive: list[_Candidate],
) -> SynthesisResult:
    """The record of the chosen candidate, with the reason for the status in words."""
    settings = problem.settings
    p = problem.to_box(best.unit)
    controller = {c.name: float(v) for c, v in zip(problem.controller, p, strict=True)}
    worst_scenario = best.found.worst
    specs = {s.name: float(v) for s, v in zip(problem.specs, best.found.robustness[0], strict=True)}
    overall = best.worst
    shown = ", ".join(f"{c.name} = {c.show(v)}" for c, v in zip(problem.controller, p, strict=True))
    weakest = min(specs, key=specs.get)
    if verdict == "success":
        status = "success"
        reason = (
            f"{shown} keeps phi_M with robustness >= {overall:.4g} (margin {settings.margin:g}) "
            f"on every scenario tried, {counts['checked']} fresh ones included"
        )
    else:
        status = "failure"
        if verdict is None:
            why = f"the budget ({settings.iterations} inner iterations) ended before the attack "
            why += "stopped finding new worst cases"
        elif verdict == "margin":
            why = f"no controller the search found reaches the margin {settings.margin:g}"
        else:
            why = "the soundness check found a violation the attack had missed, and the budget "
            why += f"({settings.iterations} inner iterations) ended"
        reason = (
            f"{why}: the best found, {shown}, has worst-case robustness {overall:.4g} "
            f"({weakest} {specs[weakest]:.4g})"
        )
        cause = _disturbance_cause(problem, archive)
        if cause:
            reason += "; " + cause
    objective = {"select": settings.select, "margin": settings.margin}
    if settings.select == "nearest":
        objective["reference"] = {
            c.name: c.in_unit(float(v))
            for c, v in zip(problem.controller, problem.to_box(rule.reference), strict=True)
        }
    return SynthesisResult(
        status=status,
        reason=reason,
        controller=controller,
        robustness=overall,
        spec_robustness=specs,
        worst_case=describe(problem, p, worst_scenario, weakest),
        objective=objective,
        disturbance=settings.disturbance,
        perception=settings.perception,
        inner_iterations=iterations,
        scenarios=counts,
        seed=seed,
        time_s=elapsed,
    )


def _disturbance_cause(problem: Problem, archive: list[_Candidate]) -> str:
    """Under `disturbance worst`: whether the declared boxes alone (exact perception, constant
    pushes at the box ends) already violate phi_M for every controller the search judged."""
    if problem.settings.disturbance != "worst":
        return ""
    exact = dataclasses.replace(problem, models={})
    pushes = structured(exact, np.random.default_rng(0))
    units = np.array([c.unit for c in archive])
    worst = pairs(exact, problem.to_box(units), pushes).min(-1)  # [candidates, scenarios]
    if (worst.min(-1) >= problem.settings.margin).any():
        return ""
    best = int(np.argmax(worst.min(-1)))
    i = int(np.argmin(worst[best]))
    boxes = ", ".join(f"{s}' [{lo:g}, {hi:g}]" for s, (lo, hi) in problem.disturbance.items())
    return (
        f"phi_M is unsatisfiable under `disturbance worst`: for every one of the {len(units)} "
        f"controllers judged, the declared boxes ({boxes}) alone, with exact perception, violate "
        f"it (at best robustness {worst[best, i]:.4g}, {pushes.origin[i]})"
    )
