"""The surrogate rollout with a controller's state: numpy and torch agree, torch's gradients
through the state match finite differences, a state the law does not read leaves the loop
bit-identical, and `replay` recomputes the state."""

import dataclasses

import numpy as np
import pytest
import torch
from synth_helpers import PI_FILTER, surrogate_trace, toy

from cegis.runtime.expr import NUMPY, Name, torch_backend
from cegis.runtime.scenario import ControllerState, ControllerTemplate
from cegis.runtime.surrogate.rollout import advance_state, initial_state, replay, rollout

X0 = np.linspace(-0.6, 0.6, 7)
ERRORS = np.sin(np.arange(11))[:, None] * 0.1 + np.zeros((11, 7))


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    return toy(tmp_path_factory.mktemp("state"), PI_FILTER)


def run(scenario, p, backend, array):
    """The batch of 7 rollouts at controller values p (p1..p4), signals as numpy arrays."""
    env = {f"p{k + 1}": array(np.full(7, v)) for k, v in enumerate(p)}
    errors = array(ERRORS)
    return rollout(
        scenario, env, {"x": array(X0)}, lambda i, x: {"x_hat": x["x"] + errors[i]}, backend=backend
    )


P = (-1.5, 0.1, -0.8, 0.4)


def test_the_state_starts_from_its_initial_value_and_updates_once_per_step(scenario):
    out = run(scenario, P, NUMPY, np.asarray)
    integral, x_filt, x_hat = (out.signals[k] for k in ("integral", "x_filt", "x_hat"))
    assert integral.shape == x_filt.shape == (7, 11)
    assert np.all(integral[:, 0] == 0) and np.all(x_filt[:, 0] == 0)
    # z(i+1) reads z(i) and y(i): the recorded value is the one the law read at step i.
    np.testing.assert_allclose(integral[:, 1:], integral[:, :-1] + x_hat[:, :-1] * 0.1)
    np.testing.assert_allclose(x_filt[:, 1:], x_filt[:, :-1] + (x_hat - x_filt)[:, :-1] * 0.4)


def test_updates_read_the_old_values_of_every_state():
    swap = ControllerTemplate(
        "swap",
        (),
        (),
        (
            ControllerState("a", Name("one"), Name("b")),
            ControllerState("b", Name("two"), Name("a")),
        ),
    )
    z = initial_state(swap, {"one": 1.0, "two": 2.0})
    assert z == {"a": 1.0, "b": 2.0}
    assert advance_state(swap, z) == {"a": 2.0, "b": 1.0}


def test_numpy_and_torch_rollouts_with_state_agree(scenario):
    a = run(scenario, P, NUMPY, np.asarray)
    tensor = lambda v: torch.as_tensor(v, dtype=torch.float64)  # noqa: E731
    b = run(scenario, P, torch_backend(), tensor)
    assert set(a.signals) == set(b.signals) >= {"x", "x_hat", "steer", "integral", "x_filt"}
    for name in a.signals:
        np.testing.assert_allclose(a.signals[name], b.signals[name].numpy(), rtol=0, atol=1e-12)


def _loss(signals) -> float:
    return (signals["x"][:, -1] ** 2).sum() + signals["steer"].sum()


def test_torch_gradients_through_the_state_match_finite_differences(scenario):
    p = torch.tensor(P, dtype=torch.float64, requires_grad=True)
    env = {f"p{k + 1}": p[k].expand(7) for k in range(4)}
    errors = torch.as_tensor(ERRORS)
    out = rollout(
        scenario,
        env,
        {"x": torch.as_tensor(X0)},
        lambda i, x: {"x_hat": x["x"] + errors[i]},
        backend=torch_backend(),
    )
    (grad,) = torch.autograd.grad(_loss(out.signals), p)
    h = 1e-6
    for k in range(4):
        up, down = list(P), list(P)
        up[k] += h
        down[k] -= h
        numeric = (
            _loss(run(scenario, up, NUMPY, np.asarray).signals)
            - _loss(run(scenario, down, NUMPY, np.asarray).signals)
        ) / (2 * h)
        assert float(grad[k]) == pytest.approx(numeric, rel=1e-5, abs=1e-7), k
    assert abs(float(grad[2])) > 1e-3 and abs(float(grad[3])) > 1e-3  # through the state only


def test_a_state_the_law_does_not_read_leaves_the_loop_bit_identical(tmp_path):
    memoryless = toy()
    kept = toy(
        tmp_path,
        {
            "  steer = clip(p1 * x_hat + p2, -1 rad, 1 rad)": (
                "  state seen : m*s = 0\n"
                "  steer = clip(p1 * x_hat + p2, -1 rad, 1 rad)\n"
                "  next seen = seen + x_hat * 100 ms"
            )
        },
    )
    env = {"p1": np.full(7, -1.5), "p2": np.full(7, 0.1)}

    def signals(scenario):
        perceive = lambda i, x: {"x_hat": x["x"] + ERRORS[i]}  # noqa: E731
        return rollout(scenario, env, {"x": X0}, perceive).signals

    a, b = signals(memoryless), signals(kept)
    assert set(b) - set(a) == {"seen"}
    for name in a:
        assert np.array_equal(a[name], b[name]), name


def test_replay_recomputes_the_state_from_the_recorded_errors(scenario):
    controller = dict(zip(("p1", "p2", "p3", "p4"), P, strict=True))
    law = ("steer", "integral", "x_filt")
    trace = surrogate_trace(scenario, ERRORS[:, 0], controller, law)
    again = replay(scenario, dataclasses.replace(trace, controls={}), controller)
    assert set(again.controls) == set(law)
    for name in law:
        np.testing.assert_allclose(again.controls[name], trace.controls[name], rtol=0, atol=1e-12)
