"""lugre-curves: CSV format, sign conventions, parameter files and errors."""
import io
import subprocess
import sys
from contextlib import redirect_stdout

import numpy as np

from lugre_estimator import curves, tyre
from lugre_estimator.params import TyreParams, load_tyre


def run(*args):
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = curves.main(list(args))
    return code, buf.getvalue()


def parse(text):
    lines = text.strip().splitlines()
    assert lines[0] == 'slip,alpha_rad,fx,fy,mz'
    return np.array([[float(v) for v in line.split(',')] for line in lines[1:]])


def test_braking_sweep_signs_and_values():
    code, out = run('--speed', '16.67', '--fz', '2000', '--sweep', 'slip', '--from', '-1',
                    '--to', '0', '--points', '11')
    assert code == 0
    d = parse(out)
    assert d.shape == (11, 5)
    np.testing.assert_allclose(d[:, 0], np.linspace(-1, 0, 11))
    assert np.all(d[:-1, 2] < 0) and d[-1, 2] == 0          # braking: Fx < 0
    ref = tyre.steady_state_slip(d[:, 0], 0.0, 16.67, 2000.0, TyreParams())
    np.testing.assert_allclose(d[:, 2], ref.fx, rtol=1e-9, atol=1e-9)


def test_alpha_sweep_signs(tmp_path):
    csv = tmp_path / 'c.csv'
    png = tmp_path / 'c.png'
    code, out = run('--speed', '19.4', '--fz', '2000', '--sweep', 'alpha', '--from', '0',
                    '--to', '0.26', '--points', '27', '--csv', str(csv), '--plot', str(png))
    assert code == 0 and out == ''
    d = parse(csv.read_text())
    assert np.all(d[1:, 3] < 0)                 # alpha > 0: Fy < 0 (ISO 8855)
    assert np.all(d[1:4, 4] > 0)                # Mz > 0 at small angles
    assert png.stat().st_size > 10_000


def test_params_file_is_used(tmp_path):
    p = tmp_path / 'p.yaml'
    p.write_text('lugre_estimator:\n  ros__parameters:\n    tyre:\n      mu_k_x: 0.375\n'
                 '      mu_s_x: 0.675\n')
    _, base = run('--speed', '10', '--fz', '1000', '--sweep', 'slip', '--from', '-1', '--to',
                  '-1', '--points', '2')
    _, low = run('--params', str(p), '--speed', '10', '--fz', '1000', '--sweep', 'slip',
                 '--from', '-1', '--to', '-1', '--points', '2')
    assert abs(parse(low)[0, 2]) < 0.6 * abs(parse(base)[0, 2])


def test_errors_exit_2_with_message(tmp_path, capsys):
    assert curves.main(['--speed', '0', '--fz', '1000', '--sweep', 'slip', '--from', '-1',
                        '--to', '0', '--points', '5']) == 2
    assert '--speed' in capsys.readouterr().err
    assert curves.main(['--speed', '5', '--fz', '1000', '--sweep', 'slip', '--from', '-1',
                        '--to', '1', '--points', '5']) == 2
    bad = tmp_path / 'bad.yaml'
    bad.write_text('lugre_estimator:\n  ros__parameters:\n    tyre:\n      sigma0_x: -1\n')
    assert curves.main(['--params', str(bad), '--speed', '5', '--fz', '1000', '--sweep',
                        'slip', '--from', '-1', '--to', '0', '--points', '5']) == 2
    assert 'tyre.sigma0_x' in capsys.readouterr().err


def test_console_script_runs_as_module(root):
    r = subprocess.run([sys.executable, '-m', 'lugre_estimator.curves', '--speed', '10',
                        '--fz', '1000', '--sweep', 'alpha', '--from', '0', '--to', '0.1',
                        '--points', '3'], capture_output=True, text=True, cwd=root)
    assert r.returncode == 0 and r.stdout.startswith('slip,alpha_rad,fx,fy,mz')


def _laws_file(tmp_path, **laws):
    import yaml
    path = tmp_path / 'laws.yaml'
    tyre_block = {'stiffness_reference_load': 4000.0, 'stribeck_road_scaling': 1.0,
                  'load_sensitivity': 0.0, 'stiffness_load_sensitivity_x': 0.0,
                  'stiffness_load_sensitivity_y': 0.0, **laws}
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'tyre': tyre_block}}}))
    return str(path)


def _braking(path, fz, *extra):
    code, out = run('--params', path, '--speed', '20', '--fz', str(fz), '--sweep', 'slip',
                    '--from', '-1', '--to', '0', '--points', '2001', *extra)
    assert code == 0
    return parse(out)


def test_load_laws_give_the_estimator_s_curve_at_a_load(tmp_path):
    """--load-laws: the curve the estimator uses on a wheel carrying --fz. At 1.5 times
    the reference load a friction law of -0.1 is theta times 0.95, a longitudinal
    stiffness law of -0.2 is sigma_0x times 0.9 (by hand here, on the model core's steady
    state); at the reference load nothing changes, and without the flag the curve is the
    set's as written."""
    import dataclasses
    for laws, theta, s0x in (({'load_sensitivity': -0.1}, 0.95, 1.0),
                             ({'stiffness_load_sensitivity_x': -0.2}, 1.0, 0.9)):
        path = _laws_file(tmp_path, **laws)
        tp = load_tyre(path)
        d = _braking(path, 6000.0, '--load-laws')
        wheel = dataclasses.replace(tp, sigma0_x=s0x * tp.sigma0_x)
        ref = tyre.steady_state_slip(d[:, 0], 0.0, 20.0, 6000.0, wheel, theta)
        np.testing.assert_allclose(d[:, 2], ref.fx, rtol=1e-9, atol=1e-9)
        raw = tyre.steady_state_slip(d[:, 0], 0.0, 20.0, 6000.0, tp)
        np.testing.assert_allclose(_braking(path, 6000.0)[:, 2], raw.fx, rtol=1e-9,
                                   atol=1e-9)
        assert np.max(np.abs(d[:, 2] - raw.fx)) > 0.02 * 6000.0
        np.testing.assert_allclose(_braking(path, 4000.0, '--load-laws')[:, 2],
                                   _braking(path, 4000.0)[:, 2], rtol=1e-12)
