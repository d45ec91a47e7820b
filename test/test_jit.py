"""The compiled kernels' disk cache is dropped when a kernel module's source changes."""
from lugre_estimator import _jit


def test_a_changed_kernel_module_drops_the_cached_kernels(tmp_path):
    """numba checks a cached kernel against its own file only; ekf's kernels inline
    _kernels' (with its constants), so an edit there must drop them all. Unchanged
    sources keep the cache."""
    for name in _jit.KERNEL_MODULES:
        (tmp_path / f'{name}.py').write_text(f'# {name}\n')
    cache = tmp_path / '__pycache__'
    cache.mkdir()
    cached = [cache / 'ekf._predict-500.py311.nbi', cache / 'ekf._predict-500.py311.1.nbc']
    for path in cached:
        path.write_bytes(b'x')
    assert _jit._drop_stale_cache(tmp_path)                 # no fingerprint yet
    assert not any(path.exists() for path in cached)
    for path in cached:
        path.write_bytes(b'x')
    assert not _jit._drop_stale_cache(tmp_path)             # nothing changed
    assert all(path.exists() for path in cached)
    (tmp_path / '_kernels.py').write_text('# _kernels, edited\n')
    assert _jit._drop_stale_cache(tmp_path)
    assert not any(path.exists() for path in cached)
    (cache / 'other.pyc').write_bytes(b'x')                  # only numba's files go
    (tmp_path / 'vehicle.py').write_text('# vehicle, edited\n')
    assert _jit._drop_stale_cache(tmp_path)
    assert (cache / 'other.pyc').exists()


def test_a_package_it_cannot_read_keeps_its_cache(tmp_path):
    """Missing sources (an installed package without them) leave the cache alone."""
    assert not _jit._drop_stale_cache(tmp_path)
