"""One cluster's LP band: least width, every point inside, never crossed inside its box."""

import numpy as np
import pytest

from cegis.runtime.learning.bands import fit_band, fit_domain, loo_box
from cegis.runtime.surrogate.error_model import Polytope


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


def test_a_band_does_not_depend_on_the_bands_fitted_before_it():
    # The LP is built once per shape and re-solved; a warm start from the last solution
    # would make a model depend on what else the process learned (found by comparing
    # `cegis model fit` with `cegis.learn` in one process).
    rng = np.random.default_rng(1)
    X, e = rng.uniform(-1, 1, (20, 2)), rng.normal(size=20)
    first, _ = fit_band(X, e)
    fit_band(rng.uniform(-1, 1, (20, 2)), rng.normal(size=20))
    again, _ = fit_band(X, e)
    assert again == first


@pytest.mark.parametrize("kind", ["oblique", "hull"])
def test_a_polytope_domain_holds_its_points_in_numpy_and_torch_and_less_than_the_box(kind):
    # A diagonal strip of states (the lane detector's look-ahead offset d + 6 sin(theta)):
    # the box around it is mostly empty, a polytope in the strip's axes is not.
    import torch

    rng = np.random.default_rng(3)
    d = rng.uniform(-1, 1, 300)
    theta = (1.5 - d) / 6 + rng.uniform(-0.02, 0.02, 300)
    X = np.column_stack([d, theta])
    domain = fit_domain(X, kind, X.std(axis=0))
    assert isinstance(domain, Polytope)
    assert domain.holds(X).all() and domain.holds(torch.from_numpy(X)).all()
    box = fit_domain(X, "box")
    grid = np.column_stack(
        [g.ravel() for g in np.meshgrid(*map(np.linspace, box.low, box.high, [60, 60]))]
    )
    share = domain.holds(grid).mean()
    assert share < 0.2  # the box's corners, where no state was seen, are left out
    e = 0.3 * d
    cluster, _ = fit_band(X, e, domain=domain)
    corners = domain.vertices()
    assert (cluster.low(corners) <= cluster.up(corners)).all()
    assert (cluster.low(X) <= e + 1e-9).all() and (e <= cluster.up(X) + 1e-9).all()


def test_the_box_domain_is_the_bounding_box():
    X = np.array([[0.0, 1.0], [2.0, -1.0], [1.0, 0.5]])
    box = fit_domain(X, "box")
    assert box.low == (0.0, -1.0) and box.high == (2.0, 1.0)
