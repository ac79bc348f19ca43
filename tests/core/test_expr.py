"""The expression language evaluates the same on numpy and torch, and prints back as text."""

import math

import numpy as np
import pytest

from cegis.runtime.expr import (
    Binary,
    Call,
    Compare,
    IfElse,
    Name,
    Num,
    Unary,
    evaluate,
    free_names,
    to_text,
    torch_backend,
)

# brake = if d <= p then min(v^2 / (2 * d), 8) else 0
LAW = IfElse(
    Compare("<=", Name("d"), Name("p")),
    Call(
        "min", (Binary("/", Binary("^", Name("v"), Num(2)), Binary("*", Num(2), Name("d"))), Num(8))
    ),
    Num(0),
)


def test_numpy_evaluation_is_elementwise():
    d = np.array([10.0, 30.0, math.inf])
    out = evaluate(LAW, {"d": d, "p": 25.0, "v": np.array([10.0, 10.0, 10.0])})
    assert out.tolist() == [5.0, 0.0, 0.0]


def test_torch_agrees_with_numpy_and_has_gradients():
    torch = pytest.importorskip("torch")
    v = torch.tensor([10.0, 12.0], dtype=torch.float64, requires_grad=True)
    out = evaluate(LAW, {"d": torch.tensor([10.0, 20.0]), "p": 25.0, "v": v}, torch_backend())
    expected = evaluate(LAW, {"d": np.array([10.0, 20.0]), "p": 25.0, "v": np.array([10.0, 12.0])})
    assert np.allclose(out.detach().numpy(), expected)
    out.sum().backward()
    assert np.allclose(v.grad.numpy(), [2 * 10 / 20, 2 * 12 / 40])


def test_free_names_and_text():
    assert free_names(LAW) == {"d", "p", "v"}
    assert to_text(LAW) == "if d <= p then min(v^2 / (2 * d), 8) else 0"
    assert to_text(Unary("-", Binary("+", Name("a"), Num(1)))) == "-(a + 1)"
