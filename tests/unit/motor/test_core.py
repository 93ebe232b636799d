"""The motor's core: its watchdog."""

from roboinfant.motor.core import watchdog_expired


def test_watchdog():
    assert watchdog_expired(None, 1.0, 0.25)
    assert not watchdog_expired(1.0, 1.2, 0.25)
    assert watchdog_expired(1.0, 1.3, 0.25)
