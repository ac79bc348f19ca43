"""A control law whose value is inf or NaN is an error naming the control, time and value."""

import dataclasses

import pytest
from shipped import shipped_scenario
from sim_scenarios import braking_scenario, lane_scenario

from cegis.cli import main
from cegis.diagnostics import CegisError
from cegis.runtime.expr import Binary, Call, Compare, IfElse, Name, Num
from cegis.runtime.sim.episode import EpisodeOptions, run_episode

SMALL = EpisodeOptions(camera_size=(64, 48), horizon=0.5)


def _with_law(scenario, law):
    controller = dataclasses.replace(scenario.controller, law=law)
    return dataclasses.replace(scenario, controller=controller)


def _run(scenario):
    return run_episode(scenario, scenario.params.complete({}), {}, SMALL)


@pytest.mark.parametrize(
    "steer, shown",
    [
        (Binary("*", Num(1e300), Call("exp", (Num(1000.0),))), "inf"),  # overflow
        (Binary("/", Name("p1"), Binary("-", Name("theta_hat"), Name("theta_hat"))), "-inf"),
        (Binary("/", Num(0.0), Num(0.0)), "nan"),
        (Binary("-", Num(0.0), Call("exp", (Num(1000.0),))), "-inf"),
    ],
)
def test_a_non_finite_steer_is_an_error_not_a_straight_drive(steer, shown):
    scenario = _with_law(lane_scenario(), (("steer", steer),))
    with pytest.raises(CegisError) as error:
        _run(scenario)
    assert str(error.value).startswith(f"control steer is {shown} at t = 0 s")


def test_a_later_non_finite_control_names_its_time():
    # Steer back while the heading exceeds 0.05 rad, then divide by zero.
    law = IfElse(
        Compare(">", Name("theta_hat"), Num(0.05)), Num(-0.3), Binary("/", Num(1.0), Num(0.0))
    )
    scenario = _with_law(lane_scenario(), (("steer", law),))
    with pytest.raises(CegisError, match=r"^control steer is inf at t = 0\.\d+ s"):
        run_episode(scenario, scenario.params.complete({"theta0": 0.2}), {}, SMALL)


def test_an_intermediate_inf_is_fine_when_the_actuator_is_finite():
    # room = 1 / 0 is inf, but brake = min(room, 8) is 8: only actuators must be finite.
    scenario = braking_scenario()
    law = (
        ("room", Binary("/", Num(1.0), Num(0.0))),
        ("brake", Call("min", (Name("room"), Num(8.0)))),
    )
    trace = _run(_with_law(scenario, law))
    assert trace.controls["brake"].tolist() == [8.0] * trace.length


def test_simulate_reports_it_in_one_line_with_no_verdict(tmp_path, capsys):
    text = shipped_scenario(
        "lane",
        {
            "terminate after 4 s": "terminate after 0.5 s",
            "  steer = clip(p1 * theta_hat + p2 * d_hat, -0.5 rad, 0.5 rad)": (
                "  steer = 1e300 rad * exp(1000)"
            ),
        },
    )
    path = tmp_path / "lane.scn"
    path.write_text(text)
    assert main(["simulate", str(path)]) == 3  # the episode could not decide: no verdict
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [err[0]] and "control steer is inf at t = 0 s" in err[0]
