"""The filter before sessions 43 and 44, for the controls that show what an earlier part
of it is for: theta's spread along vx (ekf._speed_ridge) off, so that neither mu's sigma
nor theta's gain carries it, and the wheel pre-filters' onset catch off. Since then part
of what those parts were added for is covered twice, and each test that uses this says
how much."""
import contextlib

from lugre_estimator import ekf

#: The filter before session 44: the wheel pre-filters average a brake onset's first
#: slowed sample away (wheel_onset_catch off). The onset catch also mends part of what
#: some older controls show, and those run without it.
BEFORE_ONSET_CATCH = dict(wheel_onset_catch=0.0)


@contextlib.contextmanager
def without_speed_spread():
    """Run the block with ekf._speed_ridge returning 0 (restored after)."""
    real = ekf._speed_ridge
    ekf._speed_ridge = lambda *args: 0.0
    try:
        yield
    finally:
        ekf._speed_ridge = real
