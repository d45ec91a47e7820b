"""The filter before session 43, for the controls that show what an earlier part of it
is for: theta's spread along vx (ekf._speed_ridge) off, so that neither mu's sigma nor
theta's gain carries it. Since then part of what those parts were added for is covered
twice, and each test that uses this says how much."""
import contextlib

from lugre_estimator import ekf


@contextlib.contextmanager
def without_speed_spread():
    """Run the block with ekf._speed_ridge returning 0 (restored after)."""
    real = ekf._speed_ridge
    ekf._speed_ridge = lambda *args: 0.0
    try:
        yield
    finally:
        ekf._speed_ridge = real
