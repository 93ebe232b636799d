"""The geometric world: what is in view, and contact when driven at the ball."""

import numpy as np

from roboinfant.lab import childhood
from roboinfant.world_sim.geometric import GeometricWorld


def test_geometric_world_contact_and_view():
    gw = GeometricWorld(2, childhood.wheel_table())
    gw.reset(np.arange(2), np.array([0.5, 0.5]), np.array([0.0, 2.0]))
    obs = gw.observe()
    assert obs.found.tolist() == [True, False]  # ahead is in view, behind-left is not
    for _ in range(200):
        gw.step(np.array([0, 0]))  # both wheels quick forward
        if gw.touching()[0]:
            break
    assert gw.touching()[0]
