"""The `synthesize` settings: declared choices and ranges, checked; the new keys in a scenario."""

import dataclasses

import pytest
from synth_helpers import toy

from cegis.diagnostics import CegisError
from cegis.runtime.scenario import SynthesizeSettings
from cegis.runtime.settings import check_fields
from cegis.runtime.synthesis.search import synthesize


def test_every_setting_declares_its_choices_or_range():
    for f in dataclasses.fields(SynthesizeSettings):
        if isinstance(f.default, str):
            assert f.default in f.metadata["choices"], f.name
        else:
            assert f.metadata["min"] <= f.default <= f.metadata["max"], f.name


@pytest.mark.parametrize(
    "change, message",
    [
        ({"perception": "sideways"}, "perception must be one of episode, step, not 'sideways'"),
        ({"disturbance": "some"}, "disturbance must be one of nominal, worst, random, not 'some'"),
        ({"select": "best"}, "select must be one of nearest, robust, inner, not 'best'"),
        ({"margin": -1.0}, "margin must be at least 0, not -1.0"),
        ({"restarts": 0}, "restarts must be at least 1, not 0"),
        ({"temperature": float("nan")}, "temperature must be at least 1e-06, not nan"),
    ],
)
def test_values_outside_the_declaration_are_refused(change, message):
    settings = dataclasses.replace(SynthesizeSettings(), **change)
    with pytest.raises(CegisError, match=message):
        check_fields(settings)
    with pytest.raises(CegisError, match=message):
        synthesize(toy(), None, {}, settings)


def test_the_synthesize_line_takes_the_new_keys(tmp_path):
    line = (
        "synthesize restarts 4, steps 20, iterations 6, attack 32, attack_steps 2, checks 2000, "
        "seed 0"
    )
    scenario = toy(
        tmp_path,
        {line: "synthesize perception step, disturbance worst, select robust, margin 0.05, seed 3"},
    )
    s = scenario.synthesize
    assert (s.perception, s.disturbance, s.select, s.margin, s.seed) == (
        "step",
        "worst",
        "robust",
        0.05,
        3,
    )


def test_the_same_seed_gives_the_same_result_and_it_is_recorded():
    model = None
    first = synthesize(toy(), model, {}, seed=11)
    again = synthesize(toy(), model, {}, seed=11)
    other = synthesize(toy(), model, {"p1": -2.0}, seed=12)
    assert first.seed == 11 and other.seed == 12
    keys = ("status", "controller", "robustness", "spec_robustness", "scenarios")
    assert [getattr(first, k) for k in keys] == [getattr(again, k) for k in keys]
    assert first.worst_case == again.worst_case
