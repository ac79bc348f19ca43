"""`select inner`: a feasible current controller is kept; one that must move lands inside the
feasible set, not on its edge; and an infeasible synthesis says why."""

import dataclasses

import pytest
from synth_helpers import band, toy, with_settings

from cegis.runtime.synthesis import search
from cegis.runtime.synthesis.result import worst_case_lines
from cegis.runtime.synthesis.search import synthesize


@pytest.fixture(scope="module")
def scenario():
    return with_settings(toy(), select="inner", depth=0.5)


def test_a_feasible_current_controller_is_kept(scenario):
    kept = synthesize(scenario, None, {"p1": -1.0, "p2": 0.0})
    assert kept.success and kept.controller == pytest.approx({"p1": -1.0, "p2": 0.0})
    assert kept.objective["select"] == "inner" and kept.objective["most_robust"] is None


def test_a_controller_that_must_move_lands_at_depth_times_the_best_worst_case(scenario):
    # p2 = 0.5 pushes x off 0 at once: infeasible for `settles`; nearest would stop at the edge
    # (margin 0.01), inner at half the most robust worst case found.
    moved = synthesize(scenario, None, {"p1": -1.0, "p2": 0.5})
    best = moved.objective["most_robust"]
    assert moved.success and best > 0.1
    assert moved.robustness >= 0.5 * best > moved.objective["declared_margin"]
    edge = synthesize(with_settings(toy(), select="nearest"), None, {"p1": -1.0, "p2": 0.5})
    assert edge.success and edge.robustness < moved.robustness


def test_a_failed_robust_pass_keeps_the_first_pass_verified_controller(scenario, monkeypatch):
    # The robust pass can end on its budget (its soundness check refuting every candidate, run
    # 8's speed seed 0) while the first pass verified a controller: that one is the answer.
    passes = []
    real = search._synthesize

    def robust_fails(scn, model, controller, settings, seed, progress):
        result = real(scn, model, controller, settings, seed, progress)
        passes.append(result)
        if settings.select == "robust":
            return dataclasses.replace(result, status="failure", reason="the budget ended")
        return result

    monkeypatch.setattr(search, "_synthesize", robust_fails)
    moved = synthesize(scenario, None, {"p1": -1.0, "p2": 0.5})
    ran = list(passes)
    assert [p.objective["select"] for p in ran] == ["nearest", "robust"]
    edge = synthesize(with_settings(toy(), select="nearest"), None, {"p1": -1.0, "p2": 0.5})
    assert moved.success and moved.controller == pytest.approx(edge.controller)
    assert moved.objective["most_robust"] is None
    assert "the robust pass verified none (the budget ended)" in moved.reason
    # the record's costs are those of both passes
    assert moved.objective["passes"] == 2
    assert moved.time_s == pytest.approx(sum(p.time_s for p in ran))
    assert moved.inner_iterations == sum(p.inner_iterations for p in ran)
    assert moved.scenarios["checked"] == sum(p.scenarios["checked"] for p in ran)


def test_an_infeasible_synthesis_names_the_spec_time_and_clusters_that_block_it(scenario):
    failed = synthesize(scenario, band("x_hat", -0.25, 0.25), {"p1": -1.0, "p2": 0.0})
    assert not failed.success
    record = failed.to_json(scenario)["worst_case"]
    assert record["fails"]["time_s"] >= 0 and record["fails"]["predicate"]
    segments = record["perception"]["x_hat"]["segments"]
    assert segments and {s["cluster"] for s in segments} <= {0, None}
    played = [s for s in segments if s["cluster"] == 0]
    assert played and played[0]["band"] == pytest.approx([-0.25, 0.25])
    text = "\n".join(worst_case_lines(record, scenario.step))
    assert record["spec"] in text and "cluster 1 at" in text and "violated from t =" in text
