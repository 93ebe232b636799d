"""Actions: the index is 5 r + l, and each names its two wheel speeds (motor's table)."""

import pytest

from roboinfant.arbiter.core import STOP_ACTION
from roboinfant.motor.core import MotorConfig, split_action, wheel_velocities


def test_action_index_is_5r_plus_l():
    assert split_action(0) == (0, 0) and split_action(24) == (4, 4)
    assert split_action(5 * 1 + 3) == (1, 3)
    mc = MotorConfig(quick=4, slow=2)
    assert wheel_velocities(mc, 5 * 0 + 4) == (4, -4)  # right quick forward, left quick back
    assert wheel_velocities(mc, STOP_ACTION) == (0, 0)
    with pytest.raises(ValueError):
        split_action(25)
