"""The classical lane detector: accurate near the lane centre, failing far from it."""

import numpy as np

from cegis.runtime.sim.perception.lane_calibration import calibrate, error_grid


def test_error_is_small_near_the_centre_and_large_far_out():
    near = error_grid([-0.2, 0.0, 0.2], [-0.05, 0.0, 0.05], positions=(10.0, 31.0))
    assert near.max() < 0.1
    far = error_grid([-1.2, 1.2], [-0.3, 0.3], positions=(10.0,))
    assert far.max() > 1.0


def test_calibration_is_deterministic_and_recovers_the_geometry():
    first = calibrate(seed=3, frames=24)
    again = calibrate(seed=3, frames=24)
    assert first.weights == again.weights
    # Both boundaries seen: d = -(left offset + right offset) / 2 + ..., as the geometry says
    # (the lane width is constant, so only the sum of the two weights is determined).
    _, left, right, _ = first.weights["both"]
    np.testing.assert_allclose(left + right, -1.0, atol=0.05)
