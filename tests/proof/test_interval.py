"""The interval backend: outward rounding where plain float intervals lose the true value, every
function's enclosure of its sampled points, and the mean-value form of the derivative backend."""

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from cegis.lang import parse_formula
from cegis.runtime.expr import (
    INTERVAL,
    INTERVAL_DUAL,
    NUMPY,
    Binary,
    Compare,
    IfElse,
    Name,
    Num,
    compile_expr,
)
from cegis.runtime.interval import Dual, Interval

mpmath.mp.dps = 40


def test_a_sum_of_tenths_holds_the_real_sum_which_float_intervals_miss():
    """0.1 + 0.1 + ... (ten times) in float64 is 0.9999999999999999, below the real sum of the
    ten float values 0.1 (1.000000000000000055...): the float interval [s, s] misses it."""
    tenth = Interval(0.1)
    total, plain = Interval(0.0), 0.0
    for _ in range(10):
        total, plain = total + tenth, plain + 0.1
    real = 10 * Fraction(0.1)
    assert not (Fraction(plain) <= real <= Fraction(plain))
    assert Fraction(float(total.lo)) <= real <= Fraction(float(total.hi))
    assert float(total.hi - total.lo) < 1e-14


def test_a_product_and_a_quotient_hold_their_real_values():
    a, b = 0.1, 3.0
    assert Fraction(a * b) != Fraction(a) * Fraction(b)  # the float product is rounded
    product = Interval(a) * Interval(b)
    assert Fraction(float(product.lo)) <= Fraction(a) * Fraction(b) <= Fraction(float(product.hi))
    quotient = Interval(1.0) / Interval(3.0)
    assert Fraction(float(quotient.lo)) < Fraction(1, 3) < Fraction(float(quotient.hi))


@pytest.mark.parametrize(
    ("name", "exact"),
    [("sin", mpmath.sin), ("cos", mpmath.cos), ("tan", mpmath.tan), ("exp", mpmath.exp)],
)
def test_library_functions_hold_the_true_value_at_points(name, exact):
    """At 2,000 points the float64 value of sin, cos, tan or exp differs from the true value
    (40 digits), so a float interval [f(x), f(x)] misses it; the interval backend's holds it."""
    x = np.random.default_rng(3).uniform(-1.4, 1.4, 2000)
    f = compile_expr(parse_formula(f"{name}(x) >= 0").left, INTERVAL)
    out = f({"x": Interval(x)})
    plain = compile_expr(parse_formula(f"{name}(x) >= 0").left, NUMPY)({"x": x})
    true = [exact(mpmath.mpf(float(v))) for v in x]
    missed = sum(mpmath.mpf(float(p)) != t for p, t in zip(plain, true, strict=True))
    assert missed > 1000
    assert all(
        mpmath.mpf(float(lo)) <= t <= mpmath.mpf(float(hi))
        for lo, hi, t in zip(out.lo, out.hi, true, strict=True)
    )


EXPRESSIONS = [
    "abs(x) - y",
    "min(x, y, 0.3) * x",
    "max(x, y) / (2 + y)",
    "clip(3 * x + y, -0.5, 0.5)",
    "sign(x) * y",
    "sqrt(abs(x) + y * y)",
    "exp(x) - log(1.5 + y)",
    "sin(4 * x) + cos(3 * y)",
    "tan(x) * y",
    "atan(x / 0.1) + atan2(y, 1.2 + x)",
    "hypot(x, y) - x^2 + y^3",
    "x / y",
]


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_every_function_holds_its_value_at_sampled_points(text):
    """Random boxes (some straddling 0, poles and turning points) and 200 points in each: the
    numpy value at every point lies in the interval value of its box."""
    rng = np.random.default_rng(7)
    centre = rng.uniform(-1.2, 1.2, (2, 300))
    radius = rng.uniform(0, 0.8, (2, 300)) * rng.uniform(0, 1, (1, 300)) ** 2
    boxes = {n: Interval(c - r, c + r) for n, c, r in zip("xy", centre, radius, strict=True)}
    expr = parse_formula(f"{text} >= 0").left
    out = compile_expr(expr, INTERVAL)(boxes)
    plain = compile_expr(expr, NUMPY)
    for _ in range(200):
        u = rng.uniform(-1, 1, (2, 300))
        point = {n: c + s * r for n, c, r, s in zip("xy", centre, radius, u, strict=True)}
        with np.errstate(all="ignore"):
            value = plain(point)
        defined = np.isfinite(value)
        assert np.all(out.contains(value)[defined])


def test_an_undecided_if_is_the_hull_of_both_branches():
    """if x > 0 then 1 + x else -1: the hull where x straddles 0, one branch elsewhere."""
    x = Name("x")
    expr = IfElse(Compare(">", x, Num(0.0)), Binary("+", Num(1.0), x), Num(-1.0))
    out = compile_expr(expr, INTERVAL)({"x": Interval([-0.5, 0.5, -2.0], [0.5, 1.0, -1.0])})
    assert out.lo[0] == -1.0 and out.hi[0] >= 1.5
    assert 1.5 - 1e-15 < out.lo[1] <= 1.5 and 2.0 <= out.hi[1] < 2.0 + 1e-15
    assert out.lo[2] == out.hi[2] == -1.0


def test_the_mean_value_form_holds_every_point():
    """f(x) in f(c) + J(X) (x - c) over boxes X, c their centres, J from the derivative backend
    (a kink of clip and abs inside some boxes)."""
    text = "tan(clip(2 * x - y, -0.5, 0.5)) * 3 + abs(y) * sin(x)"
    expr = parse_formula(f"{text} >= 0").left
    rng = np.random.default_rng(11)
    c = rng.uniform(-1, 1, (2, 400))
    r = rng.uniform(0, 0.2, (2, 400))
    grads = np.eye(2)
    seeded = {
        n: Dual(Interval(c[i] - r[i], c[i] + r[i]), Interval(np.broadcast_to(grads[i], (400, 2))))
        for i, n in enumerate("xy")
    }
    dual = compile_expr(expr, INTERVAL_DUAL)(seeded)
    at_centre = compile_expr(expr, INTERVAL)({n: Interval(c[i]) for i, n in enumerate("xy")})
    plain = compile_expr(expr, NUMPY)
    for _ in range(100):
        u = rng.uniform(-1, 1, (2, 400))
        x = c + u * r
        form = at_centre
        for i in range(2):
            form = form + dual.grad[..., i] * Interval(x[i] - c[i])
        value = plain({"x": x[0], "y": x[1]})
        assert np.all(form.contains(value))
        assert np.all(dual.value.contains(value))
    assert math.isfinite(float(np.max(dual.grad.hi)))
