"""The one decorator the compiled kernels share.

``kernel`` is numba's ``njit`` with the on-disk cache and numpy's floating-point error
model: a division by zero gives inf or nan, as numpy's does, instead of a check and
branch on every division that would raise ZeroDivisionError. No kernel divides by zero
on valid data (none ever raised), and where a state could go non-finite the filter's
own finiteness checks catch it (a divergence restart, counted). The results are bit
for bit the same; the filter cycle is about 1 % faster.

numba checks a cached kernel against its own file only, so a kernel that calls one in
another module (ekf's call _kernels', _spin_kernels' and vehicle's) keeps running the
callee's old code, and the old values of its constants, after that module is edited:
results that look plausible and are wrong. On import the kernel modules' sources are
fingerprinted, and when the fingerprint changed the package's cached kernels are
dropped (``make clean-numba`` does the same by hand). An installed, unedited package
keeps its cache.
"""
import hashlib
from pathlib import Path

from numba import njit

#: the modules whose kernels call each other's
KERNEL_MODULES = ('_jit', '_kernels', '_spin_kernels', 'attitude', 'ekf', 'noise', 'radius',
                  'vehicle')


def _drop_stale_cache(here: Path = Path(__file__).resolve().parent) -> bool:
    """Drop the package's cached kernels (``__pycache__/*.nbi``, ``*.nbc``) if the kernel
    modules' sources changed since the fingerprint beside them was written; True if it
    dropped them. A read-only or missing cache directory is left alone."""
    try:
        digest = hashlib.sha1()
        for name in KERNEL_MODULES:
            digest.update((here / f'{name}.py').read_bytes())
        cache = here / '__pycache__'
        stamp = cache / 'kernels.sha1'
        new = digest.hexdigest()
        if stamp.is_file() and stamp.read_text() == new:
            return False
        for path in list(cache.glob('*.nbi')) + list(cache.glob('*.nbc')):
            path.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(new)
        return True
    except OSError:
        return False


_drop_stale_cache()

kernel = njit(cache=True, error_model='numpy')
