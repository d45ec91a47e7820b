"""The warm-up compiles what a replay needs, so that the first real run starts from
numba's cache instead of compiling for a minute."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: In a fresh interpreter: the warm-up, then every demo bag replayed with the shipped
#: parameters. Prints the compiled entry points (kernels called from Python, with their
#: argument types) that the bags used and the warm-up had not. A kernel called only from
#: other kernels is part of its callers' cached code and is not listed.
SCRIPT = r'''
import gc, glob, io, os, sys, tempfile
from numba.core.registry import CPUDispatcher
from lugre_estimator import warmup
from lugre_estimator.replay import replay

def entry_points():
    return {(d.py_func.__module__ + '.' + d.py_func.__qualname__, str(sig))
            for d in gc.get_objects()
            if isinstance(d, CPUDispatcher) and d.py_func.__module__.startswith('lugre_estimator')
            for sig in d.overloads}

root = sys.argv[1]
warmup.warm_up()
before = entry_points()
assert len(before) > 20, before
with tempfile.TemporaryDirectory() as tmp:
    for bag in sorted(glob.glob(os.path.join(root, 'bags', '*.mcap'))):
        replay(bag, os.path.join(root, 'config', 'mid_size_car.yaml'),
               os.path.join(tmp, 'out.mcap'), progress=False, stream=io.StringIO())
for name, sig in sorted(entry_points() - before):
    print(name, sig)
'''


def test_the_warm_up_compiles_every_kernel_the_demo_bags_use():
    """After ``python -m lugre_estimator.warmup`` (which make runs once after installing),
    replaying any demo bag calls no compiled kernel with argument types that the warm-up
    did not already compile and cache. Without a warm-up the first replay would compile
    them all: about a minute on a two-core host from a cold cache."""
    out = subprocess.run([sys.executable, '-c', SCRIPT, ROOT], capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == '', 'compiled after the warm-up:\n' + out.stdout


def test_a_cold_cache_is_told_from_a_warm_one(tmp_path):
    """The node compiles every path before it subscribes when the cache is cold
    (warmup.cache_is_cold): a copy of the package without its __pycache__ is cold, the
    installed one, warmed by make, is not."""
    import shutil
    shutil.copytree(os.path.join(ROOT, 'lugre_estimator'), tmp_path / 'lugre_estimator',
                    ignore=shutil.ignore_patterns('__pycache__'))
    ask = 'from lugre_estimator import warmup; print(warmup.cache_is_cold())'
    for where, cold in ((str(tmp_path), 'True'), (ROOT, 'False')):
        out = subprocess.run([sys.executable, '-c', ask], capture_output=True, text=True,
                             timeout=120, cwd=where, env={**os.environ, 'PYTHONPATH': where})
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.strip() == cold, (where, out.stdout)


def test_a_replay_on_a_cold_cache_says_it_compiles_first(tmp_path, monkeypatch, capsys):
    """lugre-replay tells why its first run is slow (a cold cache), and is quiet about it
    with --quiet or a warm cache."""
    from lugre_estimator import warmup
    from lugre_estimator.replay import main
    bag = os.path.join(ROOT, 'bags', 'step_steer.mcap')
    for cold, quiet, told in ((True, False, True), (True, True, False), (False, False, False)):
        monkeypatch.setattr(warmup, 'cache_is_cold', lambda cold=cold: cold)
        args = [bag, '--output', str(tmp_path / 'out.mcap')] + (['--quiet'] if quiet else [])
        assert main(args) == 0
        assert ('compiling the filter\'s kernels first' in capsys.readouterr().err) == told
