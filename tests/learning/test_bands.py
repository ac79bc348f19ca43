"""One cluster's LP band: least width, every point inside, never crossed inside its box."""

import numpy as np
import pytest

from cegis.runtime.learning.bands import fit_band, loo_box


def test_points_on_two_parallel_lines_give_exactly_those_lines():
    x = np.linspace(0, 10, 21)
    X = np.concatenate([x, x])[:, None]
    e = np.concatenate([0.5 * x - 1, 0.5 * x + 2])
    cluster, width = fit_band(X, e)
    assert cluster.low.coef[0] == pytest.approx(0.5, abs=1e-6)
    assert cluster.low.bias == pytest.approx(-1, abs=1e-6)
    assert cluster.up.bias == pytest.approx(2, abs=1e-6)
    assert width == pytest.approx(3, abs=1e-6)
    assert cluster.domain.low == (0.0,) and cluster.domain.high == (10.0,) and cluster.points == 42


def test_one_point_and_a_constant_coordinate_are_fine():
    single, width = fit_band(np.array([[2.0, -1.0]]), np.array([0.3]), margin=2.0)
    assert width == 0 and single.low(np.array([2.0, -1.0])) == single.up(np.array([2.0, -1.0]))
    X = np.column_stack([np.linspace(0, 1, 9), np.full(9, 4.0)])
    flat, _ = fit_band(X, np.linspace(-1, 1, 9) ** 2)
    assert flat.domain.low[1] == flat.domain.high[1] == 4.0
    assert flat.low.coef[1] == 0.0 and flat.up.coef[1] == 0.0
    assert (flat.low(X) <= np.linspace(-1, 1, 9) ** 2).all()


def test_the_band_is_uncrossed_at_every_vertex_of_its_box():
    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, (30, 2))
    e = 3 * X[:, 0] * X[:, 1]  # a saddle: tight linear ends would cross in the corners
    cluster, _ = fit_band(X, e)
    corners = cluster.domain.vertices()
    assert (cluster.low(corners) <= cluster.up(corners) + 1e-12).all()
    assert (cluster.low(X) <= e).all() and (e <= cluster.up(X)).all()


def test_a_band_through_three_points_does_not_cross_by_a_rounding_error():
    # A plane through three points: low and up are the same plane up to the solver's last bits,
    # which made them cross by 9e-16 at a corner of the box (found by the property test).
    X = np.array([[25.5087471, -0.6111908], [33.30516052, 0.55078125], [22.18520355, 1.0]])
    e = np.array([1.97851562, 3.0, -2.0])
    cluster, _ = fit_band(X.astype(np.float32).astype(float), e.astype(np.float32).astype(float))
    corners = cluster.domain.vertices()
    assert (cluster.low(corners) <= cluster.up(corners)).all()


def test_margins_widen_box_and_band_by_their_leave_one_out_gaps():
    X = np.array([[0.0], [1.0], [2.0], [4.0]])
    box = loo_box(X, margin=1.0)
    assert box.low == (-1.0,) and box.high == (6.0,)
    tight, _ = fit_band(X, np.zeros(4))
    wide, _ = fit_band(X, np.array([0.0, 0.1, -0.1, 0.0]), margin=2.0)
    assert tight.domain.high == (4.0,) and wide.domain.high == (8.0,)
    assert wide.up(np.array([[1.0]])) > 0.1 and wide.low(np.array([[2.0]])) < -0.1
