"""Compiling the shipped case studies: the Scenario objects the runtime consumes, in SI units."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from cegis.diagnostics import CegisError
from cegis.lang import analyze, load, load_specs, parse_formula
from cegis.runtime import expr as rx
from cegis.runtime.mtl import formula as f
from cegis.runtime.scenario import Normal, Options, Range

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lane():
    return load(ROOT / "scenarios" / "lane.scn")


@pytest.fixture(scope="module")
def braking():
    return load(ROOT / "scenarios" / "braking.scn")


def test_lane_parameters_are_in_si_with_their_declared_unit(lane):
    assert lane.name == "lane_keeping"
    assert lane.params.names == ("d0", "theta0", "v0")
    v0 = lane.params["v0"]
    assert v0.unit == "km/h" and v0.scale == pytest.approx(1 / 3.6)
    assert v0.distribution == Range(pytest.approx(15 / 3.6), pytest.approx(25 / 3.6))
    assert lane.params["d0"].distribution == Range(-0.4, 0.4)
    assert lane.step == pytest.approx(0.05) and lane.horizon == 4.0 and lane.steps == 81


def test_lane_world_agents_and_perception(lane):
    assert lane.world.name == "pybullet.straight_road"
    assert lane.world.properties == {"lanes": rx.Num(3.0), "lane_width": rx.Num(3.5)}
    (ego,) = lane.agents
    assert ego.name == "ego" and ego.kind == "Car" and ego.placement is None
    assert ego.properties["lane_offset"] == rx.Name("d0")
    assert [(b.module, b.output) for b in lane.perception] == [
        ("lane_camera", "d_hat"),
        ("compass", "theta_hat"),
        ("speedometer", "v_hat"),
    ]


def test_lane_controller_law_is_the_papers(lane):
    c = lane.controller
    assert c.name == "lane_feedback" and c.param_names == ("p1", "p2")
    assert c.initial() == {"p1": -0.5, "p2": -0.8}
    assert (c.params[0].low, c.params[0].high) == (-6.0, 0.0)
    ((target, law),) = c.law
    assert target == "steer"
    assert rx.free_names(law) == {"p1", "p2", "theta_hat", "d_hat"}
    env = {"p1": -0.5, "p2": -0.8, "theta_hat": 0.1, "d_hat": 0.2}
    assert rx.evaluate(law, env) == pytest.approx(-0.5 * 0.1 - 0.8 * 0.2)
    assert rx.evaluate(law, {**env, "d_hat": 5.0}) == pytest.approx(-0.5)  # clipped at -0.5 rad


def test_lane_surrogate(lane):
    s = lane.surrogate
    assert s.state == ("d", "theta", "v")
    assert s.alpha["theta"] == rx.Binary("-", rx.Name("ego.heading"), rx.Name("road.heading"))
    assert s.initial == {"d": rx.Name("d0"), "theta": rx.Name("theta0"), "v": rx.Name("v0")}
    theta = next(d for d in s.dynamics if d.state == "theta")
    # theta' = v / 2.5 m * tan(steer)
    value = rx.evaluate(theta.rhs, {"v": 5.0, "steer": 0.1})
    assert value == pytest.approx(5.0 / 2.5 * math.tan(0.1))
    d_hat = next(r for r in s.perceive if r.output == "d_hat")
    assert d_hat.error_inputs == ("d + 6 * sin(theta)", "theta") and d_hat.truth == "d"
    theta_hat = next(r for r in s.perceive if r.output == "theta_hat")
    assert theta_hat.error_inputs is None
    assert [spec.name for spec in s.specs] == ["bounded", "settles"]
    assert [spec.name for spec in lane.specs] == ["bounded", "settles"]
    assert lane.signal_units == {"d": "m", "theta": "rad"}
    assert lane.falsify.budget == 200 and lane.falsify.sampler == "bayesian"
    assert lane.synthesize.restarts == 8
    assert (lane.learn.method, lane.learn.domain, lane.learn.bound) == ("tree", "cell", 0.15)


def test_braking_scenario(braking):
    assert braking.step == pytest.approx(0.1) and braking.horizon == 15.0
    car_yaw = braking.params["car_yaw"]
    assert car_yaw.distribution.high == pytest.approx(math.radians(30))
    blockade = next(a for a in braking.agents if a.name == "blockade")
    assert blockade.placement.relation == "ahead" and blockade.placement.reference == "ego"
    follower = next(a for a in braking.agents if a.name == "follower")
    assert follower.placement.relation == "behind"
    c = braking.controller
    assert c.param_names == ("p1", "p2", "p3")
    assert (c.params[0].unit, c.params[0].initial) == ("m", 25.0)
    assert (c.params[1].low, c.params[1].high, c.params[1].initial) == (0.0, 15.0, 7.02)
    ((target, law),) = c.law
    assert target == "brake"
    env = {"p1": 25.0, "p2": 7.0, "p3": 1.5, "v_hat": 8.0}
    # v^2 / (2 (d_hat - p3)) + 0.3 m/s^2: stop p3 before the cones, and come to rest
    assert rx.evaluate(law, {**env, "d_hat": 20.0}) == pytest.approx(64 / (2 * 18.5) + 0.3)
    assert rx.evaluate(law, {**env, "d_hat": 5.0}) == pytest.approx(2.5)  # at most 2.5 m/s^2
    assert rx.evaluate(law, {**env, "d_hat": 30.0}) == pytest.approx(1.0)  # (8 - 7) / 1 s
    assert rx.evaluate(law, {**env, "d_hat": math.inf}) == 0.0
    assert braking.observe == {}  # the follower's gap is a surrogate state
    assert braking.surrogate.alpha["d_car"] == rx.Name("follower.gap")
    assert [s.name for s in braking.surrogate.specs] == ["no_collision", "not_rear_ended"]
    assert [s.name for s in braking.specs] == ["no_collision", "not_rear_ended"]  # phi_S
    assert braking.surrogate.perceive[0].error_inputs == ("d",)


def test_load_specs():
    specs = load_specs(ROOT / "specs" / "lane.mtl")
    assert specs.signals == {"d": "m", "theta": "rad"}
    settles = specs.spec("settles").formula
    assert isinstance(settles, f.Eventually) and settles.interval == f.Interval(0.0, 4.0)
    assert isinstance(settles.arg, f.Always) and settles.arg.interval == f.UNBOUNDED


def test_other_distributions_and_disturbance(tmp_path):
    (tmp_path / "s.mtl").write_text("signal d : m\nspec ok = always (d >= 0)\n")
    text = (ROOT / "scenarios" / "braking.scn").read_text()
    text = text.replace('"../specs/braking.mtl"', '"s.mtl"')
    text = text.replace("gap0      = Range(8, 16) m", "gap0 = Normal(12, 2, 8, 16) m")
    text = text.replace("param car_hue   = Range(0, 1)", "param car_hue   = Options([0, 0.5, 1])")
    text = text.replace("d'     = -v + [-0.12, 0.12]", "d' = -v + [-0.5, 0.5]")
    text = text.replace("require no_collision, not_rear_ended", "require ok")
    text = text.replace("require no_collision, not_rear_ended  #", "require ok  #")
    (tmp_path / "b.scn").write_text(text)
    scenario = load(tmp_path / "b.scn")
    assert scenario.params["gap0"].distribution == Normal(12.0, 2.0, 8.0, 16.0)
    assert scenario.params["car_hue"].distribution == Options((0.0, 0.5, 1.0))
    d = next(x for x in scenario.surrogate.dynamics if x.state == "d")
    assert d.disturbance == (-0.5, 0.5) and d.rhs == rx.Unary("-", rx.Name("v"))


def test_load_raises_every_error_with_positions(tmp_path):
    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace("km/h", "km/hr").replace("budget 200", "budgit 200")
    (tmp_path / "specs").mkdir()
    (tmp_path / "specs" / "lane.mtl").write_text((ROOT / "specs" / "lane.mtl").read_text())
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "lane.scn").write_text(text)
    with pytest.raises(CegisError) as error:
        load(tmp_path / "scenarios" / "lane.scn")
    assert [(d.code, d.line) for d in error.value.diagnostics] == [("E301", 11), ("E222", 44)]


def test_load_of_a_missing_file_is_a_cegis_error(tmp_path):
    with pytest.raises(CegisError, match="cannot read"):
        load(tmp_path / "none.scn")


def test_parse_formula_accepts_rtamt_syntax_unchanged():
    formula = parse_formula("always[0:10]((x >= 0) and (eventually[0:5](y > 1)))")
    assert formula == f.Always(
        f.And(
            f.Predicate(rx.Name("x"), ">=", rx.Num(0.0)),
            f.Eventually(f.Predicate(rx.Name("y"), ">", rx.Num(1.0)), f.Interval(0.0, 5.0)),
        ),
        f.Interval(0.0, 10.0),
    )


@pytest.mark.parametrize(
    "text,expected",
    [
        ("always x >= 0 and y > 1", "((always (x >= 0)) and (y > 1))"),
        ("not x > 0 or y < 1 -> z > 0", "(((not (x > 0)) or (y < 1)) implies (z > 0))"),
        ("x > 0 until[0, 500 ms] y > 0", "((x > 0) until[0:0.5] (y > 0))"),
        ("historically[0:2] x > 0 since y > 0", "((historically[0:2] (x > 0)) since (y > 0))"),
        ("prev x > 0 and previous y > 1", "((prev (x > 0)) and (prev (y > 1)))"),
        ("eventually[1 s, inf] (x + 1) >= 0", "(eventually[1:inf] (x + 1 >= 0))"),
        ("a > 1 implies b > 2 implies c > 3", "((a > 1) implies ((b > 2) implies (c > 3)))"),
        ("once[0:1 min] x > 0", "(once[0:60] (x > 0))"),
        ("next true", "(next true)"),
    ],
)
def test_parse_formula_precedence_and_units(text, expected):
    assert f.to_text(parse_formula(text)) == expected


def test_parse_formula_checks_names_and_units_against_given_signals():
    assert parse_formula("d <= 1 m", {"d": "m"}) == f.Predicate(rx.Name("d"), "<=", rx.Num(1.0))
    assert parse_formula("d <= 50 cm", {"d": "m"}).right == rx.Num(0.5)
    with pytest.raises(CegisError) as error:
        parse_formula("d <= 1 rad and z > 0", {"d": "m"}, file="f.mtl")
    assert [(d.code, d.column) for d in error.value.diagnostics] == [("E302", 1), ("E201", 16)]
    assert error.value.diagnostics[0].file == "f.mtl"


def test_parse_formula_syntax_error_is_positioned():
    with pytest.raises(CegisError) as error:
        parse_formula("always[0:10] (x >= 0")
    (d,) = error.value.diagnostics
    assert (d.code, d.line, d.column) == ("E103", 1, 14)


def test_e_takes_features_of_the_surrogate_state_in_si(tmp_path):
    from cegis.lang import load

    text = (ROOT / "scenarios" / "lane.scn").read_text()
    text = text.replace("E(d, theta)", "E(d + 6 m * sin(theta), theta)")
    text = text.replace('"../specs/lane.mtl"', f'"{ROOT / "specs" / "lane.mtl"}"')
    path = tmp_path / "features.scn"
    path.write_text(text)
    relation = load(path).surrogate.perceive[0]
    assert relation.error_inputs == ("d + 6 * sin(theta)", "theta")
    assert relation.feature_units == ("m", "rad")  # a feature's unit, as lint infers it
    states = {"d": np.array([0.5]), "theta": np.array([0.1]), "v": np.array([5.0])}
    expected = np.array([[0.5 + 6 * np.sin(0.1), 0.1]])
    assert relation.feature_values(states) == pytest.approx(expected)


def test_braking_confused_is_braking_with_the_400_frame_detector_and_lints_clean(braking):
    path = ROOT / "scenarios" / "braking_confused.scn"
    assert analyze(path.read_text(), str(path)).diagnostics == []
    confused = load(path)
    assert [(b.module, b.output) for b in confused.perception] == [
        ("cone_detector_400", "d_hat"),
        ("speedometer", "v_hat"),
    ]
    # Everything else, the law and the synthesize and certify settings included, is
    # braking.scn's: the two case studies differ in the detector, and in the learner and the
    # campaign budget, which the confused study keeps as its recorded runs had them (braking.scn
    # moved on in runs 6, 7 and 13).
    recorded = dataclasses.replace(braking.learn, method="gmm", domain="hull", max_clusters=20)
    assert confused.learn == recorded
    assert braking.falsify.budget == 400
    assert confused.falsify == dataclasses.replace(braking.falsify, budget=200)
    same = dataclasses.replace(
        confused,
        name=braking.name,
        source=braking.source,
        perception=braking.perception,
        learn=braking.learn,
        falsify=braking.falsify,
    )
    assert same == braking
