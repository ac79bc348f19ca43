"""`cegis lint` refuses, at its position, every value a run would refuse: world, agent and
perception properties outside their declared range (also through parameters), settings that are
not one of their choices or out of range, episodes too long or too finely sampled."""

import dataclasses
from pathlib import Path

import pytest

from cegis.lang import analyze, load
from cegis.runtime.builtins import BUILTINS
from cegis.runtime.falsify.samplers import SAMPLERS, register_sampler
from cegis.runtime.scenario import (
    BUILTIN_SAMPLERS,
    CertifySettings,
    FalsifySettings,
    LearnSettings,
    SynthesizeSettings,
)

ROOT = Path(__file__).resolve().parents[2]


def shipped(name: str, spec: str) -> str:
    text = (ROOT / "scenarios" / name).read_text()
    return text.replace(f'"../specs/{spec}"', f'"{ROOT / "specs" / spec}"')


LANE = shipped("lane.scn", "lane.mtl")
BRAKING = shipped("braking.scn", "braking.mtl")

# (id, scenario, text replaced, replacement, code, the part of the replacement pointed at)
CASES = [
    ("lanes-0", LANE, "with lanes 3", "with lanes 0", "E406", "0"),
    ("lanes-1000000", LANE, "with lanes 3", "with lanes 1000000", "E406", "1000000"),
    ("lane-width-negative", LANE, "lane_width 3.5 m", "lane_width -3.5 m", "E406", "-3.5 m"),
    ("camera-width-0", LANE, "-> d_hat ", "-> d_hat with width 0 ", "E406", "0"),
    ("camera-height-negative", LANE, "-> d_hat ", "-> d_hat with height -5 ", "E406", "-5"),
    ("camera-width-fraction", LANE, "-> d_hat ", "-> d_hat with width 64.5 ", "E406", "64.5"),
    ("camera-height-metres", LANE, "-> d_hat ", "-> d_hat with height 48 m ", "E302", "48 m"),
    ("horizon-1e9", LANE, "terminate after 4 s", "terminate after 1e9 s", "E406", "1e9 s"),
    ("step-1-us", LANE, "step 50 ms", "step 1 us", "E406", "1 us"),
    ("too-many-steps", LANE, "after 4 s", "after 1001 s", "E406", "1001 s"),
    ("lane-beyond-lanes", LANE, "with lane 1,", "with lane 3,", "E406", "3"),
    ("lane-fraction", LANE, "with lane 1,", "with lane 1.5,", "E406", "1.5"),
    ("speed-below-0", LANE, "with speed v0", "with speed v0 - 20 km/h", "E406", "v0 - 20 km/h"),
    ("hue-above-1", BRAKING, "car_hue car_hue", "car_hue 1.5", "E406", "1.5"),
    ("blockade-2-lanes", BRAKING, "v_traffic\n", "v_traffic, with lanes 2\n", "E406", "2"),
    ("traffic-backwards", BRAKING, "traffic_speed v_traffic", "traffic_speed -v_traffic", "E406",
     "-v_traffic"),
    ("blockade-behind", BRAKING, "Blockade ahead of ego", "Blockade behind ego", "E214",
     "behind ego"),
    ("two-blockades", BRAKING, "\nfollower = ",
     "\nb2 = new Blockade ahead of ego by 9 m\nfollower = ", "E214", "Blockade ahead of ego by 9"),
    ("range-overflows", LANE, "Range(-0.4, 0.4) m", "Range(-1e308, 1e308) m", "E401",
     "param d0"),
    ("bounds-overflow", LANE, "p1 in [-6, 0]", "p1 in [-1e308, 1e308]", "E401", "p1 in"),
    ("sampler-nosuch", LANE, "sampler bayesian", "sampler nosuch", "E407", "nosuch"),
    ("falsify-seed-negative", LANE, "budget 200, seed 0", "budget 200, seed -1", "E406", "-1"),
    ("falsify-seed-huge", LANE, "budget 200, seed 0", "budget 200, seed 1e30", "E406", "1e30"),
    ("falsify-budget-0", LANE, "budget 200", "budget 0", "E406", "0"),
    ("synthesize-restarts-0", LANE, "restarts 8", "restarts 0", "E406", "0"),
    ("synthesize-seed-negative", LANE, "restarts 8, seed 0", "restarts 8, seed -2", "E406", "-2"),
    ("certify-n-negative", LANE, "certify n 1000", "certify n -5", "E406", "-5"),
    ("certify-n-fraction", LANE, "certify n 1000", "certify n 10.5", "E405", "10.5"),
    ("certify-n-name", BRAKING, "certify n 1000", "certify n all", "E405", "all"),
    ("certify-confidence-1", LANE, "confidence 0.95", "confidence 1", "E406", "1"),
    ("certify-confidence-low", BRAKING, "confidence 0.95", "confidence 0.1", "E406", "0.1"),
    ("certify-unknown-key", LANE, "certify n 1000", "certify worlds 1000", "E222", "worlds"),
    ("certify-n-twice", LANE, "certify n 1000", "certify n 1000, n 20", "E202", "n 20"),
    ("learn-bound-seconds", LANE, "bound 0.15", "bound 0.15 s", "E302", "s"),
    ("learn-bound-negative", LANE, "bound 0.15", "bound -15 cm", "E406", "-15 cm"),
    ("synthesize-margin-unit", LANE, "margin 0.01", "margin 1 cm", "E405", "cm"),
]  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_a_value_a_run_would_refuse_is_a_positioned_lint_error(case):
    _, base, old, new, code, target = case
    assert base.count(old) >= 1
    text = base.replace(old, new, 1)
    errors = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert [d.code for d in errors] == [code], [d.format() for d in errors]
    offset = text.index(new) + new.index(target) if target in new else text.index(target)
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    assert (errors[0].line, errors[0].column) == (line, column), errors[0].format()


def test_a_learn_bound_may_be_written_in_the_learned_outputs_unit(tmp_path):
    shipped = next(x for x in LANE.splitlines() if x.startswith("learn "))
    path = tmp_path / "s.scn"
    path.write_text(LANE.replace(shipped, "learn bound 15 cm"))
    assert load(path).learn.bound == pytest.approx(0.15)
    # two learned outputs in metres and radians: no one unit, so a plain number in SI
    both = LANE.replace(shipped, "learn bound 15 cm").replace(
        "theta_hat = theta", "theta_hat = theta + E(theta)"
    )
    (error,) = [d for d in analyze(both, "/w/s.scn").diagnostics if d.is_error]
    assert error.code == "E405" and "d_hat: m, theta_hat: rad" in error.message


def test_a_value_read_from_parameters_is_checked_over_their_whole_range():
    # lanes from a parameter: lane 1 is refused when n = 1, named in the message
    text = LANE.replace("with lanes 3,", "with lanes n,").replace(
        "param d0 ", "param n = Options([1, 2, 3])\nparam d0 "
    )
    (error,) = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert error.code == "E406" and "less than lanes (1)" in error.message
    assert "when n = 1" in error.message
    assert not [
        d
        for d in analyze(text.replace("Options([1, ", "Options(["), "/w/s.scn").diagnostics
        if d.is_error
    ]
    # a speed that goes negative only at the low end of its range
    text = LANE.replace("with speed v0", "with speed v0 - 16 km/h")
    (error,) = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert "when v0 = 15 km/h" in error.message
    assert not [
        d
        for d in analyze(
            LANE.replace("with speed v0", "with speed v0 - 15 km/h"), "/w/s.scn"
        ).diagnostics
        if d.is_error
    ]
    # a name where a number is needed
    text = LANE.replace("with speed v0", "with speed kind").replace(
        "param d0 ", 'param kind = Options(["slow", "fast"])\nparam d0 '
    )
    (error,) = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert error.code == "E406" and "takes a number, not the name 'slow'" in error.message


# owner -> (scenario, the statement's line as shipped, its head, the properties it sets)
STATEMENTS = {
    "pybullet.straight_road": (
        LANE.replace("with lane 1,", "with lane 0,"),
        "world pybullet.straight_road",
        {},
    ),
    "pybullet.cone_blockade": (
        BRAKING,
        "world pybullet.cone_blockade",
        {"traffic_speed": "v_traffic"},
    ),
    "Car": (
        LANE,
        "ego = new Car",
        {"lane": "1", "lane_offset": "d0", "heading": "theta0", "speed": "v0"},
    ),
    "Blockade": (
        BRAKING,
        "blockade = new Blockade ahead of ego by d0,",
        {"car_hue": "car_hue", "car_yaw": "car_yaw"},
    ),
    "Follower": (BRAKING, "follower = new Follower behind ego by gap0,", {"speed": "v0"}),
    "lane_camera": (LANE, "perception lane_camera -> d_hat", {}),
    "cone_detector": (BRAKING, "perception cone_detector -> d_hat", {}),
    "cone_detector_400": (
        BRAKING.replace("perception cone_detector ", "perception cone_detector_400 "),
        "perception cone_detector_400 -> d_hat",
        {},
    ),
}


def declared_ranges():
    owners = [*BUILTINS.worlds, *BUILTINS.agent_kinds]
    found = [(o.name, q) for o in owners for q in o.properties]
    found += [(m.name, q) for m in BUILTINS.perception for q in m.options]
    return [(o, q) for o, q in found if q.low is not None or q.high is not None]


@pytest.mark.parametrize(
    ("owner", "q"), declared_ranges(), ids=[f"{o}.{q.name}" for o, q in declared_ranges()]
)
def test_lint_accepts_every_declared_range_up_to_its_ends_and_no_further(owner, q):
    base, head, props = STATEMENTS[owner]
    shipped_line = next(line for line in base.splitlines() if line.startswith(head))
    unit = f" {q.unit}" if q.unit else ""
    for value, refused in ((q.low, False), (q.high, False), (q.low, True), (q.high, True)):
        if value is None:
            continue
        if refused:
            value = value - 1 if value == q.low else value + 1
        settings = {**props, q.name: f"{value:g}{unit}"}
        line = head + " " + ", ".join(f"with {k} {v}" for k, v in settings.items())
        text = base.replace(shipped_line, line, 1)
        codes = [d.code for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
        assert codes == (["E406"] if refused else []), (line, codes)


def test_the_shipped_sampler_names_are_the_registry_and_parse_as_written():
    assert set(BUILTIN_SAMPLERS) == set(SAMPLERS)
    text = LANE.replace("sampler bayesian", "sampler cross-entropy")
    assert not [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    text = LANE.replace("sampler bayesian", "sampler cross - entropy")
    (error,) = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert error.code == "E407" and error.hint == "did you mean 'cross-entropy'?"


def test_a_sampler_registered_in_the_program_is_a_choice_and_names_must_parse():
    class Mine(SAMPLERS["random"]):
        pass

    register_sampler("my-sampler.v2", Mine)
    try:
        text = LANE.replace("sampler bayesian", "sampler my-sampler.v2")
        assert not [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    finally:
        del SAMPLERS["my-sampler.v2"]
    for bad in ("two words", "-dash", "x/y", ""):
        with pytest.raises(ValueError, match="so that a scenario file can name it"):
            register_sampler(bad, Mine)


def test_every_setting_field_carries_its_declaration():
    for cls in (FalsifySettings, SynthesizeSettings, LearnSettings, CertifySettings):
        for f in dataclasses.fields(cls):
            assert f.metadata, f"{cls.__name__}.{f.name} declares nothing lint could check"


def _limits():
    """(field, side, limit, whole) of every numeric limit of the `learn` line. A seed's max,
    2^63 - 1, is left out: .scn numbers are read as floats, which cannot hold it."""
    for f in dataclasses.fields(LearnSettings):
        for side in ("min", "max"):
            if side in f.metadata and float(f.metadata[side]) == f.metadata[side]:
                yield f.name, side, f.metadata[side], f.type == "int"


@pytest.mark.parametrize(("name", "side", "limit", "whole"), list(_limits()))
def test_a_learn_setting_takes_its_declared_limit_and_refuses_beyond_it(name, side, limit, whole):
    step = 1 if whole else 0.5
    beyond = limit - step if side == "min" else limit + step
    shipped = next(line for line in LANE.splitlines() if line.startswith("learn "))
    for value, codes in ((limit, []), (beyond, ["E406"])):
        text = LANE.replace(shipped, f"learn domain box, calibrate none, {name} {value}")
        found = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
        assert [d.code for d in found] == codes, (name, value, [d.message for d in found])
        if codes:
            bound = "at least" if side == "min" else "at most"
            assert f"must be {bound} {limit:g}" in found[0].message


@pytest.mark.parametrize(
    ("line", "says"),
    [
        ("learn margin 0.2", "widens box domains only"),
        ("learn domain oblique, margin 0.2", "widens box domains only"),
        ("learn choose score, folds 0, calibrate none", "it needs clusters 0 and folds 2-20"),
        ("learn folds 0", "it needs folds 2-20, not folds 0 (or calibrate none)"),
        ("learn choose score, folds 5, clusters 3", "not clusters 3 and folds 5"),
        ("learn method gmm, domain cell", "it needs method tree, not method gmm"),
    ],
)
def test_learn_settings_that_cannot_go_together_are_a_lint_error_at_the_learn_line(line, says):
    shipped = next(x for x in LANE.splitlines() if x.startswith("learn "))
    text = LANE.replace(shipped, line)
    (error,) = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert error.code == "E406" and says in error.message, error.format()
    assert (error.line, error.column) == (text[: text.index(line)].count("\n") + 1, 1)


def test_a_refused_learn_value_is_not_also_reported_as_a_conflict():
    shipped = next(x for x in LANE.splitlines() if x.startswith("learn "))
    text = LANE.replace(shipped, "learn choose score, folds 50")
    errors = [d for d in analyze(text, "/w/s.scn").diagnostics if d.is_error]
    assert [d.code for d in errors] == ["E406"] and "folds must be at most 20" in errors[0].message
