"""flake8 over the package, tests, examples and benchmarks (cf. ament_flake8: 99 columns)."""
import subprocess
import sys


def test_flake8(root):
    r = subprocess.run([sys.executable, '-m', 'flake8', '--max-line-length', '99',
                        'lugre_estimator', 'test', 'examples', 'benchmarks'],
                       cwd=root, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
