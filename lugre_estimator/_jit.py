"""The one decorator the compiled kernels share.

``kernel`` is numba's ``njit`` with the on-disk cache and numpy's floating-point error
model: a division by zero gives inf or nan, as numpy's does, instead of a check and
branch on every division that would raise ZeroDivisionError. No kernel divides by zero
on valid data (none ever raised), and where a state could go non-finite the filter's
own finiteness checks catch it (a divergence restart, counted). The results are bit
for bit the same; the filter cycle is about 1 % faster.
"""
from numba import njit

kernel = njit(cache=True, error_model='numpy')
