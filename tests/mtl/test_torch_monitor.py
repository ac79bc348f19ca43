"""The torch monitor: exact mode equals numpy, smooth mode converges to it and has dense,
correct gradients (checked against finite differences)."""

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis_profiles import examples
from mtl_strategies import SETTINGS, formulas, plateau_signal

from cegis.diagnostics import CegisError
from cegis.runtime.expr import Call, Name, Num
from cegis.runtime.mtl import torch_monitor
from cegis.runtime.mtl.formula import (
    Always,
    And,
    Eventually,
    Historically,
    Implies,
    Interval,
    Next,
    Not,
    Or,
    Predicate,
    Previous,
    Since,
    Until,
    to_text,
)
from cegis.runtime.mtl.monitor import robustness

X = Predicate(Name("x"), ">=", Num(0.0))
Y = Predicate(Name("y"), "<=", Num(0.5))
ABS = Predicate(Call("abs", (Name("x"),)), "<=", Num(1.0))
# One formula over every kind of operator, with windows cut at both ends of the trace.
MIXED = Or(
    Always(Implies(X, Eventually(Y, Interval(0, 3))), Interval(0, 6)),
    And(Until(ABS, Not(Y), Interval(1, 4)), Since(Historically(X, Interval(0, 2)), Previous(Y))),
)


@st.composite
def batches(draw, max_len: int = 16):
    n = draw(st.integers(1, max_len))
    rows = draw(st.integers(1, 3))
    out = {}
    for name, infinite in (("x", False), ("y", False), ("z", True)):
        out[name] = np.stack([draw(plateau_signal(n, infinite)) for _ in range(rows)])
    return out


@settings(max_examples=examples(80), **SETTINGS)
@given(st.data())
def test_exact_mode_equals_numpy_per_trace(data):
    dt = data.draw(st.sampled_from((1.0, 0.1)))
    formula = data.draw(formulas(4, dt))
    signals = data.draw(batches())
    tensors = {k: torch.tensor(v) for k, v in signals.items()}
    ours = torch_monitor.robustness(formula, tensors, dt).numpy()
    for row in range(signals["x"].shape[0]):
        expected = robustness(formula, {k: v[row] for k, v in signals.items()}, dt)
        np.testing.assert_array_equal(ours[row], expected, err_msg=to_text(formula))


@settings(max_examples=examples(40), **SETTINGS)
@given(st.data())
def test_smooth_mode_tends_to_exact(data):
    formula = data.draw(formulas(3, 1.0))
    signals = {k: torch.tensor(v) for k, v in data.draw(batches()).items()}
    exact = torch_monitor.robustness(formula, signals, 1.0).numpy()
    smooth = torch_monitor.robustness(formula, signals, 1.0, temperature=1e-6).numpy()
    finite = np.isfinite(exact)
    assert np.array_equal(np.isfinite(smooth), finite), to_text(formula)
    assert np.array_equal(smooth[~finite], exact[~finite])
    np.testing.assert_allclose(smooth[finite], exact[finite], atol=1e-3, err_msg=to_text(formula))


def _signals(batch: int, n: int, seed: int) -> dict[str, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    return {
        k: torch.randn(batch, n, generator=gen, dtype=torch.float64, requires_grad=True)
        for k in ("x", "y")
    }


@pytest.fixture(params=["doubling", "blocks"])
def smooth_windows(request, monkeypatch):
    """Run a test with both smooth window algorithms (short windows use doubling by default)."""
    if request.param == "blocks":
        monkeypatch.setattr(torch_monitor, "_DOUBLING_UP_TO", 1)
    return request.param


def test_smooth_window_algorithms_agree(monkeypatch):
    s = _signals(3, 300, 4)
    f = And(Eventually(X, Interval(2, 150)), Always(Or(X, Y)))
    doubling = torch_monitor.robustness(f, s, 1.0, temperature=0.2)
    monkeypatch.setattr(torch_monitor, "_DOUBLING_UP_TO", 1)
    blocks = torch_monitor.robustness(f, s, 1.0, temperature=0.2)
    torch.testing.assert_close(doubling, blocks, rtol=0, atol=1e-9)


def test_smooth_gradient_matches_finite_differences(smooth_windows):
    s = _signals(2, 12, 0)

    def rho(x, y):
        return torch_monitor.robustness(MIXED, {"x": x, "y": y}, 1.0, temperature=0.3)[:, :5]

    assert torch.autograd.gradcheck(rho, (s["x"], s["y"]), eps=1e-6, atol=1e-5)


def test_exact_gradient_matches_finite_differences_away_from_ties():
    s = _signals(2, 12, 1)

    def rho(x, y):
        return torch_monitor.robustness(MIXED, {"x": x, "y": y}, 1.0)[:, :5]

    out = rho(s["x"], s["y"])
    assert torch.isfinite(out).all()
    assert torch.autograd.gradcheck(rho, (s["x"], s["y"]), eps=1e-7, atol=1e-5)


def test_smooth_gradient_is_dense_where_exact_is_sparse(smooth_windows):
    x = _signals(1, 20, 2)["x"]
    f = Always(X, Interval(0, 10))
    (exact_grad,) = torch.autograd.grad(torch_monitor.robustness(f, {"x": x})[0, 0], x)
    (smooth_grad,) = torch.autograd.grad(
        torch_monitor.robustness(f, {"x": x}, temperature=0.5)[0, 0], x
    )
    assert int((exact_grad != 0).sum()) == 1
    assert bool((smooth_grad[0, :11] > 0).all()) and bool((smooth_grad[0, 11:] == 0).all())
    assert float(smooth_grad.sum()) == pytest.approx(1.0)


@pytest.mark.parametrize("temperature", [None, 0.1])
def test_gradients_stay_finite_with_infinities(temperature, smooth_windows):
    x = torch.tensor(
        [[0.5, math.inf, -1.0, 2.0, -math.inf, 0.3]], dtype=torch.float64, requires_grad=True
    )
    y = torch.tensor([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]], dtype=torch.float64, requires_grad=True)
    f = Or(Next(Next(X)), And(Always(Y, Interval(2, 3)), Until(X, Y, Interval(1, 9))))
    rho = torch_monitor.robustness(f, {"x": x, "y": y}, 1.0, temperature)
    rho.sum().backward()
    assert torch.isfinite(y.grad).all() and torch.isfinite(x.grad).all()
    assert rho[0, -1] == math.inf  # next at the last sample, as in the exact semantics


def test_lane_keeping_batch_shape_and_gradient():
    gen = torch.Generator().manual_seed(3)
    d = (torch.randn(8, 100, generator=gen, dtype=torch.float64) * 0.5).requires_grad_(True)
    settles = Eventually(
        Always(Predicate(Call("abs", (Name("d"),)), "<=", Num(0.3))), Interval(0, 4)
    )
    rho = torch_monitor.robustness(settles, {"d": d}, dt=0.05, temperature=0.05)
    assert rho.shape == (8, 100)
    rho[:, 0].sum().backward()
    assert torch.isfinite(d.grad).all() and bool((d.grad != 0).any())


def test_errors_name_the_signal_and_index():
    with pytest.raises(CegisError, match=r"signal 'x' is NaN at index \(1, 2\)"):
        x = torch.zeros(2, 4, dtype=torch.float64)
        x[1, 2] = math.nan
        torch_monitor.robustness(X, {"x": x})
    with pytest.raises(CegisError, match="signal 'y' is missing"):
        torch_monitor.robustness(Y, {"x": torch.zeros(1, 3)})
    with pytest.raises(CegisError, match="temperature"):
        torch_monitor.robustness(X, {"x": torch.zeros(1, 3)}, temperature=0.0)
