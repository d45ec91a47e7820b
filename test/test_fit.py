"""lugre-fit: Table 1 -> at least as close as Table 2, a round trip, .tir files, bad input."""
import copy
import csv
import dataclasses
import math
import os

import numpy as np
import pytest

from lugre_estimator import curves as curves_cli
from lugre_estimator import fit as fit_cli
from lugre_estimator import mf, tyre
from lugre_estimator.params import TyreParams, load_tyre, load_vehicle

DATA = os.path.join(os.path.dirname(__file__), 'data')
TIR61 = os.path.join(DATA, 'mf61_205_55R16.tir')
TIR52 = os.path.join(DATA, 'pac2002_225_45R17.tir')
TABLE1 = '0.178,1.55,2193,0.432;0.244,1.5,1936,-0.132;0.247,2.56,-15.53,-3.92'


def magic_formula(x, B, C, D, E):
    """Bakker, Nyborg, Pacejka 1987, written out here independently of the package."""
    bx = B * x
    return D * np.sin(C * np.arctan(bx - E * (bx - np.arctan(bx))))


def rms_over_peak(model, ref):
    return float(np.sqrt(np.mean((model - ref) ** 2)) / np.max(np.abs(ref)))


def run_fit(tmp_path, *args, name='tyre.yaml'):
    out = tmp_path / name
    code = fit_cli.main(list(args) + ['--output', str(out)])
    return code, out


def test_table1_fit_is_at_least_as_close_as_table2(tmp_path):
    # The paper's conditions: Fx in pure braking at 60 km/h, Fy and Mz in pure cornering at
    # 70 km/h, Fn = 2000 N; the paper also chose the patch shape (here: --fit-shape).
    code, out = run_fit(tmp_path, '--mf', TABLE1, '--fz', '2000', '--speed',
                        f'{60 / 3.6},{70 / 3.6}', '--band', 'none', '--fit-shape',
                        '--mz-weight', '0.3')
    assert code == 0
    fitted = load_tyre(str(out))
    s = np.linspace(0.0, 1.0, 201)
    a = np.linspace(0.0, 15.0, 151)
    mf_x = magic_formula(100 * s, 0.178, 1.55, 2193.0, 0.432)
    mf_y = magic_formula(a, 0.244, 1.5, 1936.0, -0.132)
    mf_m = -magic_formula(a, 0.247, 2.56, -15.53, -3.92)       # SAE sign -> restoring > 0
    scores = {}
    for name, tp in (('table2', TyreParams()), ('fitted', fitted)):
        fx = -tyre.steady_state_slip(-s, 0.0, 60 / 3.6, 2000.0, tp).fx
        f = tyre.steady_state_slip(0.0, np.radians(a), 70 / 3.6, 2000.0, tp)
        scores[name] = np.array([rms_over_peak(fx, mf_x), rms_over_peak(-f.fy, mf_y),
                                 rms_over_peak(f.mz, mf_m)])
    # Table 2 itself: 0.075 / 0.031 / 0.19 (test_tyre_steady_state); the fit must not be worse
    assert np.all(scores['fitted'] <= scores['table2']), scores
    assert scores['fitted'][0] < 0.5 * scores['table2'][0]      # Fx markedly better


def test_round_trip_recovers_known_parameters(tmp_path):
    truth = TyreParams(sigma0_x=640.0, mu_k_x=0.82, mu_s_x=1.24, sigma0_y=520.0, mu_k_y=0.71,
                       mu_s_y=1.18, stribeck_velocity=5.5, stribeck_exponent=0.8)
    params = tmp_path / 'truth.yaml'
    fit_cli.write_params(str(params), truth, ['truth'])
    rows = []
    for v in (10.0, 25.0):
        for sweep, lo, hi in (('slip', -1.0, 0.0), ('alpha', 0.0, 0.35)):
            out = tmp_path / f'{sweep}_{v}.csv'
            assert curves_cli.main(['--params', str(params), '--speed', str(v), '--fz', '3000',
                                    '--sweep', sweep, '--from', str(lo), '--to', str(hi),
                                    '--points', '121', '--csv', str(out)]) == 0
            with open(out) as f:
                for r in csv.DictReader(f):
                    keep = r if sweep == 'slip' else {**r, 'fx': ''}
                    rows.append({**keep, 'speed': v, 'mz': ''})
    data = tmp_path / 'measured.csv'
    with open(data, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['slip', 'alpha_rad', 'speed', 'fx', 'fy', 'mz'])
        w.writeheader()
        w.writerows(rows)
    code, out = run_fit(tmp_path, '--csv', str(data), '--fz', '3000')
    assert code == 0
    got = load_tyre(str(out))
    for name in ('sigma0_x', 'mu_k_x', 'mu_s_x', 'sigma0_y', 'mu_k_y', 'mu_s_y',
                 'stribeck_velocity', 'stribeck_exponent'):
        assert getattr(got, name) == pytest.approx(getattr(truth, name), rel=0.02), name


# ---------------------------------------------------------------------------------------
# .tir files
# ---------------------------------------------------------------------------------------

def test_tir_reader_matches_the_formulas_closed_form_points():
    """Independent numbers from the MF definitions: peak D, slope B C D at the origin."""
    t = mf.load_tir(TIR52)                       # no pressure terms, no camber
    fz = t.fnomin
    assert fz == 5000.0 and t.longvl == pytest.approx(16.67) and t.version.startswith('MF 5.2')
    k = np.linspace(-1, 0, 20001)
    fx = t.fx0(k)
    # peak |Fx| = D + SVx = PDX1 Fz (SVx = PVX1 Fz, tiny)
    assert np.max(np.abs(fx)) == pytest.approx(1.2541 * fz, rel=1e-4)
    # slope at the origin: Kx = PKX1 Fz (dfz = 0), shifted by SHx = PHX1
    h = 1e-6
    slope = (t.fx0(-2.1e-4 + h) - t.fx0(-2.1e-4 - h)) / (2 * h)
    assert slope == pytest.approx(22.11 * fz, rel=1e-4)
    # lateral: Kya = PKY1 Fz0 sin(2 atan(Fz / (PKY2 Fz0))); INTERFACE sign: Fy < 0, alpha > 0
    kya = 17.21 * fz * math.sin(2 * math.atan(1 / 2.012))
    a0 = -math.atan(0.0021)                      # alpha_y = tan(alpha) + SHy = 0
    slope_y = (t.fy0(a0 + h) - t.fy0(a0 - h)) / (2 * h)
    assert slope_y == pytest.approx(-kya / math.cos(a0) ** 2, rel=1e-4)
    assert np.max(np.abs(t.fy0(np.radians(np.linspace(0, 30, 3001))))) == pytest.approx(
        (1.0512 - 0.0351) * fz, rel=1e-4)           # |Dy| less the shift SVy on this side
    # restoring aligning moment at small slip angles
    assert t.mz0(np.radians(2.0)) > 0 > t.mz0(np.radians(-2.0))


def test_tir_pressure_terms_follow_mf61():
    t = mf.load_tir(TIR61)
    dpi = (230000 - 220000) / 220000
    mux = 1.182 * (1 - 0.0912 * dpi + 0.0483 * dpi ** 2)
    assert np.max(np.abs(t.fx0(np.linspace(-1, 0, 20001)))) == pytest.approx(
        mux * 4500 + abs(-2.1e-5 * 4500), rel=1e-4)
    same = mf.load_tir(TIR61, pressure=220000.0)
    assert np.max(np.abs(same.fx0(np.linspace(-1, 0, 20001)))) == pytest.approx(
        1.182 * 4500 + abs(-2.1e-5 * 4500), rel=1e-4)


def test_crlf_and_lf_files_read_the_same(tmp_path):
    raw = open(TIR61, 'rb').read()
    assert b'\r\n' in raw                        # the fixture keeps its CRLF endings
    lf = tmp_path / 'lf.tir'
    lf.write_bytes(raw.replace(b'\r\n', b'\n'))
    a, b = mf.read_tir(TIR61), mf.read_tir(str(lf))
    assert a['values'] == b['values'] and len(a['values']) > 150


@pytest.mark.parametrize('path', [TIR61, TIR52])
def test_tir_fit_meets_the_curve_targets(tmp_path, path):
    code, out = run_fit(tmp_path, '--tir', path, '--report', str(tmp_path / 'fit.png'))
    assert code == 0 and (tmp_path / 'fit.png').stat().st_size > 10000
    tp = load_tyre(str(out))
    t = mf.load_tir(path)
    v = 60 / 3.6
    s = np.linspace(0.0, 1.0, 201)
    a = np.radians(np.linspace(0.0, 15.0, 151))
    ref_x, ref_y = t.fx0(-s), t.fy0(a)
    fx = tyre.steady_state_slip(-s, 0.0, v, t.fnomin, tp).fx
    fy = tyre.steady_state_slip(0.0, a, v, t.fnomin, tp).fy
    assert rms_over_peak(fx, ref_x) <= 0.06
    assert rms_over_peak(fy, ref_y) <= 0.05
    assert np.max(np.abs(fx)) == pytest.approx(np.max(np.abs(ref_x)), rel=0.05)
    assert np.max(np.abs(fy)) == pytest.approx(np.max(np.abs(ref_y)), rel=0.05)
    text = out.read_text()
    assert 'RMS/peak' in text and 'ignored (combined-slip' in text


@pytest.mark.parametrize('path', [TIR61, TIR52])
def test_tir_fit_writes_the_files_load_sensitivity(tmp_path, path):
    """The LuGre curves of one load cannot tell how friction changes with load; the
    file can: the peak of the Magic Formula is D = (PDX1 + PDX2 dfz) Fz (and likewise in
    y), so its relative sensitivity at FNOMIN is PDX2 / PDX1 (PDY2 / PDY1); the written
    value is their mean to within the curves' shift terms."""
    code, out = run_fit(tmp_path, '--tir', path)
    assert code == 0
    t = mf.load_tir(path)
    expect = 0.5 * (t.get('PDX2') / t.get('PDX1') + t.get('PDY2') / t.get('PDY1'))
    ls = load_tyre(str(out)).load_sensitivity
    assert ls < -0.05 and abs(ls - expect) < 0.015, (ls, expect)
    assert 'load sensitivity of friction from the file' in out.read_text()


def _tir_number(path, key):
    """A coefficient read straight from the file's text (not through mf.py)."""
    for line in open(path, encoding='utf-8'):
        parts = line.split('$')[0].split('=')
        if len(parts) == 2 and parts[0].strip() == key:
            return float(parts[1])
    raise KeyError(key)


@pytest.mark.parametrize('fz', [None, 3500.0])
def test_tir_fit_writes_the_files_lateral_relaxation_length_when_asked(tmp_path, fz):
    """Magic Formula 5.2's lateral relaxation length, sigma_alpha = PTY1 sin(2 atan(Fz /
    (PTY2 Fz0))) R0 (zero camber, unit scaling factors), at the fit load: 0.573 m for the
    PAC2002 file at its FNOMIN. --relaxation-length-y file writes it; without it the
    report gives it and the block keeps the lumped model's own (0)."""
    load = ['--fz', str(fz)] if fz else []
    fz0 = _tir_number(TIR52, 'FNOMIN')
    expect = (_tir_number(TIR52, 'PTY1') * _tir_number(TIR52, 'UNLOADED_RADIUS')
              * math.sin(2.0 * math.atan((fz or fz0) / (_tir_number(TIR52, 'PTY2') * fz0))))
    code, out = run_fit(tmp_path, '--tir', TIR52, *load, '--relaxation-length-y', 'file')
    assert code == 0
    assert load_tyre(str(out)).relaxation_length_y == pytest.approx(expect, abs=1e-4)
    assert 'lateral relaxation length from the file' in out.read_text()
    code, out = run_fit(tmp_path, '--tir', TIR52, *load, name='default.yaml')
    assert code == 0 and load_tyre(str(out)).relaxation_length_y == 0.0
    assert f'{expect:.4f} m; not written' in out.read_text()


def test_a_relaxation_length_given_or_refused(tmp_path, capsys):
    """A number is written as given (with --csv and --mf too); "file" with a file that has
    no PTY1, PTY2 (the MF 6.1 fixture), a negative length or a word are refused, each
    with a message naming the option or the parameter."""
    code, out = run_fit(tmp_path, '--tir', TIR61, '--relaxation-length-y', '0.31')
    assert code == 0 and load_tyre(str(out)).relaxation_length_y == 0.31
    code, out = run_fit(tmp_path, '--mf', '10,1.9,4000,0.97', '--fz', '4000', '--speed', '16.7',
                        '--relaxation-length-y', '0.45', name='mf.yaml')
    assert code == 0 and load_tyre(str(out)).relaxation_length_y == 0.45
    for value, message in (('file', 'gives no lateral relaxation length'),
                           ('-0.2', 'relaxation_length_y'), ('long', 'a length in m')):
        code, _ = run_fit(tmp_path, '--tir', TIR61, '--relaxation-length-y', value,
                          name='bad.yaml')
        assert code == 2
        assert message in capsys.readouterr().err


@pytest.mark.parametrize('path, fz', [(TIR61, 3600.0), (TIR61, None), (TIR52, None)])
def test_tir_fit_writes_the_files_rolling_radius_against_load(tmp_path, path, fz):
    """MF 6.1's effective rolling radius R_e = R_omega - (Fz0 / Cz) (DREFF atan(BREFF
    rho) + FREFF rho), rho = Fz / Fz0: the written slope is its derivative at the fit
    load, here by a central difference of that expression."""
    args = ('--tir', path) + (('--fz', str(fz)) if fz else ())
    code, out = run_fit(tmp_path, *args)
    assert code == 0
    t = mf.load_tir(path)
    cz, b, d, f = (t.get(k) for k in ('VERTICAL_STIFFNESS', 'BREFF', 'DREFF', 'FREFF'))
    fz0 = t.fnomin
    fz = fz or fz0

    def r_e(load):
        rho = load / fz0
        return -(fz0 / cz) * (d * np.arctan(b * rho) + f * rho)

    expect = (r_e(fz + 1.0) - r_e(fz - 1.0)) / 2.0
    got = load_tyre(str(out)).radius_load_slope
    assert got < 0 and got == pytest.approx(expect, rel=1e-3)
    assert 'effective rolling radius against load from the file' in out.read_text()


def test_a_file_without_the_radius_data_leaves_the_radius_fixed(tmp_path):
    text = ''.join(line for line in open(TIR61) if not line.strip().startswith('BREFF'))
    cut = tmp_path / 'no_breff.tir'
    cut.write_text(text)
    code, out = run_fit(tmp_path, '--tir', str(cut))
    assert code == 0 and load_tyre(str(out)).radius_load_slope == 0.0


def test_file_convention_with_positive_cornering_stiffness_is_undone(tmp_path):
    text = open(TIR52).read().replace('PDY1\t= -1.0512', 'PDY1\t= 1.0512').replace(
        'PKY1\t= -17.21', 'PKY1\t= 17.21')
    flipped = tmp_path / 'flipped.tir'
    flipped.write_text(text)
    a = np.radians(np.linspace(0.5, 15, 30))
    t = mf.load_tir(str(flipped))
    assert np.all(t.fy0(a) < 0) and t.mz0(np.radians(2.0)) > 0


def test_output_feeds_the_other_tools(tmp_path):
    code, out = run_fit(tmp_path, '--tir', TIR52, '--base', 'config/small_robot_car.yaml')
    assert code == 0
    import io
    from lugre_estimator.replay import replay
    alone = tmp_path / 'alone.yaml'                  # a tyre block and nothing else
    assert fit_cli.main(['--tir', TIR61, '--output', str(alone)]) == 0
    assert replay('bags/cruise.mcap', str(alone), str(tmp_path / 'out.mcap'),
                  progress=False, stream=io.StringIO()) == 0
    assert (tmp_path / 'out.mcap').stat().st_size > 10000
    assert load_vehicle(str(out)) == load_vehicle('config/small_robot_car.yaml')
    assert load_tyre(str(out)).sigma0_x != TyreParams().sigma0_x
    assert curves_cli.main(['--params', str(out), '--speed', '10', '--fz', '3000', '--sweep',
                            'slip', '--from', '-1', '--to', '0', '--points', '5',
                            '--csv', str(tmp_path / 'c.csv')]) == 0


# ---------------------------------------------------------------------------------------
# Bad input: a clear message, exit status 2, nothing written
# ---------------------------------------------------------------------------------------

def _fails(tmp_path, capsys, args, message):
    code, out = run_fit(tmp_path, *args)
    err = capsys.readouterr().err
    assert code == 2 and not out.exists(), err
    assert message in err, err


def test_bad_files_and_options_are_named(tmp_path, capsys):
    _fails(tmp_path, capsys, ['--tir', str(tmp_path / 'nope.tir')], 'cannot read')
    junk = tmp_path / 'junk.tir'
    junk.write_text('[MDI_HEADER]\nFILE_TYPE = \'tir\'\n')
    _fails(tmp_path, capsys, ['--tir', str(junk)], 'not a Magic Formula property file')
    text = open(TIR52).read()
    for key, message in (('PKY1', 'PKY1 (the cornering stiffness)'),
                         ('FNOMIN', 'FNOMIN (the nominal load)')):
        broken = tmp_path / f'no_{key}.tir'
        broken.write_text('\n'.join(line for line in text.split('\n')
                                    if not line.startswith(key + '\t')))
        _fails(tmp_path, capsys, ['--tir', str(broken)], message)
    mm = tmp_path / 'inch.tir'
    mm.write_text(text.replace("LENGTH\t\t= 'meter'", "LENGTH\t\t= 'inch'"))
    _fails(tmp_path, capsys, ['--tir', str(mm)], "LENGTH = 'inch' is not supported")
    _fails(tmp_path, capsys, ['--mf', TABLE1], '--mf needs --fz')
    _fails(tmp_path, capsys, ['--mf', '1,2,3', '--fz', '2000', '--speed', '10'],
           'four finite numbers')
    _fails(tmp_path, capsys, ['--tir', TIR52, '--speed', '-3'], 'speeds must be > 0')
    _fails(tmp_path, capsys, ['--tir', TIR52, '--road-scaling', '2'],
           '--road-scaling 2: must be within [0, 1]')


def test_a_curve_still_rising_at_the_end_of_its_sweep_is_refused(tmp_path, capsys):
    # Table 1's braking curve measured to 4 % slip only: it peaks near 12 %, and nothing in
    # the points tells mu_s from mu_k
    data = tmp_path / 'short.csv'
    with open(data, 'w') as f:
        f.write('slip,fz,speed,fx\n')
        for s in np.linspace(0.0, 0.04, 30):
            f.write(f'{-s},2000,16.7,{-magic_formula(100 * s, 0.178, 1.55, 2193.0, 0.432)}\n')
    _fails(tmp_path, capsys, ['--csv', str(data)], 'has no peak')


def test_a_curve_that_levels_off_is_fitted_with_mu_s_at_mu_k(tmp_path):
    # C = 1: D sin(atan(B x)) never falls; from 47 % slip on it is within 0.5 % of D: its
    # locked-wheel friction is its peak. lugre-fit had refused it as a curve without a
    # peak; it has one, at the level it keeps.
    code, out = run_fit(tmp_path, '--mf', '0.178,1.0,2193,0', '--fz', '2000', '--speed',
                        '16.7')
    assert code == 0
    tp = load_tyre(str(out))
    s = np.linspace(0.0, 1.0, 201)
    fx = -tyre.steady_state_slip(-s, 0.0, 16.7, 2000.0, tp).fx
    target = magic_formula(100 * s, 0.178, 1.0, 2193.0, 0.0)
    assert rms_over_peak(fx, target) < 0.01
    assert abs(fx.max() / target.max() - 1.0) < 0.01


def test_a_fit_that_cannot_follow_the_data_is_refused(tmp_path, capsys):
    rng = np.random.default_rng(3)
    data = tmp_path / 'noise.csv'
    with open(data, 'w') as f:
        f.write('slip,fz,speed,fx\n')
        for s in np.linspace(-1, 0, 60):
            f.write(f'{s},3000,15,{rng.normal(0, 2000) - 1500 * (s < -0.5)}\n')
    _fails(tmp_path, capsys, ['--csv', str(data)], 'did not reach a usable parameter set')


def test_csv_errors_name_the_line(tmp_path, capsys):
    data = tmp_path / 'bad.csv'
    data.write_text('slip,fx\n-0.1,-2000\n-0.2,abc\n')
    _fails(tmp_path, capsys, ['--csv', str(data), '--fz', '3000', '--speed', '10'],
           'bad.csv:3: column fx')
    data.write_text('slip,torque\n-0.1,-2000\n')
    _fails(tmp_path, capsys, ['--csv', str(data)], 'unknown column(s) torque')


def test_a_file_without_units_section_is_read_as_si(tmp_path):
    text = open(TIR52).read()
    start, end = text.index('[UNITS]'), text.index('[MODEL]')
    bare = tmp_path / 'bare.tir'
    bare.write_text(text[:start] + text[end:])
    k = np.linspace(-1, 0, 50)
    assert np.array_equal(mf.load_tir(str(bare)).fx0(k), mf.load_tir(TIR52).fx0(k))
    kn = tmp_path / 'kn.tir'                    # and a kN file scales the load
    kn.write_text(text.replace("FORCE\t\t= 'newton'", "FORCE\t\t= 'kN'").replace(
        'FNOMIN\t\t= 5000', 'FNOMIN\t\t= 5'))
    assert mf.load_tir(str(kn)).fnomin == 5000.0


def _pac_braking_error(tp, v):
    """RMS over peak of the LuGre pure-braking curve at speed v against the PAC2002 file's
    Fx0 (which does not depend on speed), slip 0 to -1."""
    t = mf.load_tir(TIR52)
    s = np.linspace(0.0, 1.0, 201)
    return rms_over_peak(tyre.steady_state_slip(-s, 0.0, v, t.fnomin, tp).fx, t.fx0(-s))


def test_below_its_speed_the_fitted_curve_keeps_the_files_shape(tmp_path):
    """A Magic Formula curve does not depend on speed; a LuGre curve with a fixed Stribeck
    velocity does (at 5 m/s it stays near the static friction to large slips: more than
    20 % of the peak off the file). lugre-fit writes its fit speed as the tyre's
    stribeck_reference_speed, below which the curve keeps its shape in slip: at 3-10 m/s
    it is then the file's as closely as at the fit speed."""
    err = _pac_braking_error
    longvl = mf.load_tir(TIR52).longvl
    _, out = run_fit(tmp_path, '--tir', TIR52, name='plain.yaml')
    tp = load_tyre(str(out))
    assert tp.stribeck_reference_speed == pytest.approx(longvl)
    at_fit = err(tp, longvl)
    assert at_fit <= fit_cli.MAIN_TARGETS['fx']
    for v in (3.0, 5.0, 10.0):
        assert err(tp, v) == pytest.approx(at_fit, rel=1e-6)
    assert err(dataclasses.replace(tp, stribeck_reference_speed=0.0), 5.0) > 0.2


@pytest.mark.parametrize('path', [TIR52, TIR61])
def test_on_a_wet_road_the_fitted_curve_is_the_files_at_its_friction_scale(tmp_path, path):
    """A Magic Formula file's road friction scale LMUX keeps the slip stiffness, so it
    stretches the curve in slip as it scales it: F(s; lambda) ~ lambda F(s / lambda; 1)
    (its peak at 15 % slip dry, 9 % at 0.6, 4.5 % at 0.3). lugre-fit writes
    stribeck_road_scaling 1, under which theta acts on the Stribeck velocity too and
    the LuGre curve on a road theta is stretched the same way: the fitted curve at theta
    = lambda is within 5 % of the peak (RMS over 0-100 % slip) of the file's at LMUX =
    lambda, at the fit speed and at 5 m/s (2.0 and 4.6 % measured), at least three times
    closer than with the friction levels alone (stribeck_road_scaling 0: 8 and 18 %,
    its wet peak 9 % above the file's, at 11 % slip). --road-scaling 0 writes 0."""
    t = mf.load_tir(path)
    _, out = run_fit(tmp_path, '--tir', path)
    tp = load_tyre(str(out))
    assert tp.stribeck_road_scaling == 1.0
    s = np.linspace(0.0, 1.0, 201)
    for lam in (0.6, 0.3):
        wet = copy.deepcopy(t)
        wet.values['LMUX'] = lam * t.get('LMUX', 1.0)
        ref = wet.fx0(-s)
        for v in (t.longvl, 5.0):
            err = [rms_over_peak(tyre.steady_state_slip(-s, 0.0, v, t.fnomin, dataclasses.replace(
                tp, stribeck_road_scaling=rs), theta=lam).fx, ref) for rs in (1.0, 0.0)]
            assert err[0] <= 0.05 and err[0] * 3 <= err[1], (lam, v, err)
    _, out0 = run_fit(tmp_path, '--tir', path, '--road-scaling', '0', name='levels.yaml')
    assert load_tyre(str(out0)).stribeck_road_scaling == 0.0


def test_speed_band_trades_some_accuracy_for_less_drift(tmp_path):
    """Fitted at one speed, the curve keeps its shape in slip above it too
    (stribeck_reference_above 1): at 30 m/s it is the file's as closely as at LONGVL,
    where the fixed-v_s model above it peaks 13 % low and is 8.5 % of the peak off. A band
    above the fit speed keeps that model there (0) and shapes its drift: closer at a speed
    it was told than the fixed-v_s model unbanded, but for a Magic Formula file, whose
    curves do not depend on speed, no closer than the single-speed fit."""
    err = _pac_braking_error
    longvl = mf.load_tir(TIR52).longvl
    _, plain = run_fit(tmp_path, '--tir', TIR52, name='plain.yaml')
    _, band = run_fit(tmp_path, '--tir', TIR52, '--band', '5,30', name='band.yaml')
    plain, band = load_tyre(str(plain)), load_tyre(str(band))
    assert plain.stribeck_reference_above == 1.0 and band.stribeck_reference_above == 0.0
    fixed = dataclasses.replace(plain, stribeck_reference_above=0.0)
    assert err(plain, 30.0) == pytest.approx(err(plain, longvl), rel=1e-6)
    assert err(fixed, 30.0) > 0.08
    assert err(band, 30.0) < 0.9 * err(fixed, 30.0)         # closer at a speed it was told
    assert err(plain, 30.0) <= err(band, 30.0)
    assert err(band, 16.67) <= fit_cli.MAIN_TARGETS['fx']    # still on target at --speed
    # below --speed the curve keeps its shape: a band speed there costs nothing
    assert err(band, 5.0) == pytest.approx(err(band, 16.67), rel=1e-6)


def test_readme_shows_the_report_the_fixture_gives(tmp_path, capsys):
    code, _ = run_fit(tmp_path, '--tir', TIR61, '--base', 'config/mid_size_car.yaml')
    assert code == 0
    printed = [line for line in capsys.readouterr().out.splitlines()
               if line.startswith(('Fx braking', 'Fy cornering', 'Mz cornering'))]
    readme = open('README.md').read()
    assert len(printed) == 7 and all(line in readme for line in printed), printed


def test_rated_load_scaling_written_either_way(tmp_path):
    """LFZO (often 0.8 in real files, and spelt LFZ0 in some) moves the rated load:
    at FNOMIN the load increment is 1/LFZO - 1 and the peak is (PDX1 + PDX2 dfz) Fz."""
    text = open(TIR52).read()
    for key in ('LFZO', 'LFZ0'):
        f = tmp_path / f'{key}.tir'
        f.write_text(text.replace('LFZO\t= 1.0', f'{key}\t= 0.8'))
        t = mf.load_tir(str(f))
        dfz = 1 / 0.8 - 1
        peak = np.max(np.abs(t.fx0(np.linspace(-1, 0, 20001))))
        assert peak == pytest.approx((1.2541 - 0.0812 * dfz) * 5000 + abs(-1.2e-5 * 5000),
                                     rel=1e-4), key
        assert 'LFZ0' not in str(mf.ignored_coefficients(t))


@pytest.mark.parametrize('fz', [2000.0, 4500.0])
def test_a_fit_at_one_load_holds_at_that_load(tmp_path, fz):
    """Curves of one load (--mf at --fz, or measured points at one load) give a block that
    holds at that load: stiffness_reference_load is written, so the estimator's friction
    and stiffness load factors are 1 there, not at the car's static load per wheel (3679
    N for the default car; lugre-fit --tir did so already). Points at loads 10 % or more
    apart are fitted at one of them, the one nearest their mean (the lower on a tie), and
    carry the load laws measured across them (test_csv_points_at_several_loads_give_the_
    load_laws): the LuGre model's own curves scale with the load, so those are 0."""
    code, out = run_fit(tmp_path, '--mf', TABLE1, '--fz', str(fz), '--speed', '16.67',
                        '--band', 'none')
    assert code == 0
    assert load_tyre(str(out)).stiffness_reference_load == fz
    assert f'holds at {fz:g} N' in out.read_text()
    rows = []
    for load in (3000.0, 5000.0):
        for s in np.linspace(-0.3, 0.0, 31):
            f = tyre.steady_state_slip(s, 0.0, 16.67, load, TyreParams())
            rows.append(dict(slip=s, alpha_rad=0.0, fz=load, speed=16.67, fx=float(f.fx)))
        for a in np.linspace(0.0, 0.25, 26):
            f = tyre.steady_state_slip(0.0, a, 16.67, load, TyreParams())
            rows.append(dict(slip=0.0, alpha_rad=a, fz=load, speed=16.67, fy=float(f.fy)))
    data = tmp_path / 'two_loads.csv'
    with open(data, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['slip', 'alpha_rad', 'fz', 'speed', 'fx', 'fy'])
        w.writeheader()
        w.writerows(rows)
    code, out = run_fit(tmp_path, '--csv', str(data), name='two.yaml')
    assert code == 0
    two = load_tyre(str(out))
    assert two.stiffness_reference_load == 3000.0
    assert abs(two.load_sensitivity) < 1e-3
    assert abs(two.stiffness_load_sensitivity_x) < 1e-3
    assert abs(two.stiffness_load_sensitivity_y) < 1e-3


def _mf_points(path, loads, d_mu, slips, angles, fz0=4000.0):
    """Pure-slip points of a Magic Formula tyre at several loads, written out here: the
    peak D = mu (1 + d_mu dfz) Fz, dfz = (Fz - fz0) / fz0, at a shape (B per unit slip, C,
    E) that does not change with the load, so that the peak per unit load and the slip
    stiffness per unit load B C D / Fz both change by 1 + d_mu dfz: about fz0 each law
    is d_mu exactly."""
    with open(path, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['slip', 'alpha_deg', 'fz', 'speed', 'fx', 'fy'])
        w.writeheader()
        for fz in loads:
            scale = 1.0 + d_mu * (fz - fz0) / fz0
            for s in slips:
                w.writerow(dict(slip=-s, alpha_deg=0.0, fz=fz, speed=20.0,
                                fx=-magic_formula(100 * s, 0.2, 1.6, 1.1 * scale * fz, 0.4)))
            for a in angles:
                w.writerow(dict(slip=0.0, alpha_deg=a, fz=fz, speed=20.0,
                                fy=-magic_formula(a, 0.25, 1.4, 1.0 * scale * fz, -0.2)))


def test_csv_points_at_several_loads_give_the_load_laws(tmp_path):
    """Measured points at several loads (a tyre rig's sweeps) carry what one load cannot
    tell, as a .tir file does: the block is fitted at the reference load (--fz, else the
    load nearest their mean) and its friction and slip-stiffness load laws are those
    measured across the loads. On a Magic Formula tyre whose peak and slip stiffness per
    unit load both fall by 12 % per unit relative load, all three laws come out -0.12."""
    data = tmp_path / 'rig.csv'
    _mf_points(data, (2500.0, 4000.0, 5500.0), -0.12, np.linspace(0.0, 1.0, 201),
               np.linspace(0.0, 15.0, 151))
    code, out = run_fit(tmp_path, '--csv', str(data))
    assert code == 0
    tp = load_tyre(str(out))
    assert tp.stiffness_reference_load == 4000.0
    for v in (tp.load_sensitivity, tp.stiffness_load_sensitivity_x,
              tp.stiffness_load_sensitivity_y):
        assert v == pytest.approx(-0.12, abs=0.002)
    text = out.read_text()
    assert 'from the points at several loads' in text and '2 other load(s)' in text
    # The other loads' sweeps are reported, not fitted, as the estimator will carry the
    # block there: by the laws it is within 1.5 % of their peaks (RMS), where the block
    # as written (the force in proportion to the load) is 3.5-4.2 % off.
    result = fit_cli.run(fit_cli.build_parser().parse_args(
        ['--csv', str(data), '--output', str(tmp_path / 'unused.yaml')]))
    others = [(c, r) for c, r in zip(result.curves, result.report) if c.with_laws]
    assert sorted((c.component, c.load) for c, _ in others) == [
        ('fx', 2500.0), ('fx', 5500.0), ('fy', 2500.0), ('fy', 5500.0)]
    for c, r in others:
        assert '(laws)' in r['curve'] and r['curve'] in text
        plain = fit_cli.curve_report(result.params, dataclasses.replace(c, with_laws=False))
        assert r['rms_over_peak'] < 0.015 and r['rms_over_peak'] < 0.5 * plain['rms_over_peak']
    # the block is the one fitted to the reference load's curves alone
    one = tmp_path / 'one.csv'
    _mf_points(one, (4000.0,), -0.12, np.linspace(0.0, 1.0, 201), np.linspace(0.0, 15.0, 151))
    code, out_one = run_fit(tmp_path, '--csv', str(one), name='one.yaml')
    assert code == 0
    assert load_tyre(str(out_one)).sigma0_x == pytest.approx(tp.sigma0_x, rel=1e-9)
    # --fz picks the reference among the loads, and must be one of them
    code, out_fz = run_fit(tmp_path, '--csv', str(data), '--fz', '5500', name='fz.yaml')
    assert code == 0 and load_tyre(str(out_fz)).stiffness_reference_load == 5500.0
    # about 5500 N the same tyre's law is -0.12 / (1 - 0.12 * 0.375) in the estimator's form
    assert load_tyre(str(out_fz)).load_sensitivity == pytest.approx(
        -0.12 * 5500 / 4000 / (1 - 0.12 * 1500 / 4000), abs=0.003)
    assert fit_cli.main(['--csv', str(data), '--fz', '3000', '--output',
                         str(tmp_path / 'bad.yaml')]) == 2
    assert not (tmp_path / 'bad.yaml').exists()


def test_sparse_points_do_not_invent_a_stiffness_law(tmp_path):
    """Sweeps too coarse to show the slope at zero slip (every 5 % of slip, where the
    first point is already near the peak) give the friction's law but leave the base
    set's slip-stiffness law, and say so."""
    data = tmp_path / 'coarse.csv'
    _mf_points(data, (2500.0, 4000.0, 5500.0), -0.12, np.linspace(0.0, 1.0, 21),
               np.linspace(0.0, 15.0, 151))
    code, out = run_fit(tmp_path, '--csv', str(data))
    assert code == 0
    tp = load_tyre(str(out))
    assert tp.load_sensitivity == pytest.approx(-0.12, abs=0.01)
    assert tp.stiffness_load_sensitivity_x == TyreParams().stiffness_load_sensitivity_x
    assert tp.stiffness_load_sensitivity_y == pytest.approx(-0.12, abs=0.002)
    assert "slip stiffness's load law not measured" in out.read_text()


def test_a_rig_s_wandering_load_and_speed_make_one_sweep(tmp_path):
    """A rig holds its load and speed only about their set points: per point they wander
    (here +-2 % of load, +-0.2 m/s). Points within 5 % of load and 0.5 m/s of speed are
    one sweep, each fitted at its own load and speed; the laws and the reference load
    come out as with exact set points (the sweep's median load)."""
    rng = np.random.default_rng(3)
    rows = []
    for set_fz in (2500.0, 4000.0, 5500.0):
        for comp, xs in (('fx', np.linspace(0.0, 1.0, 201)), ('fy', np.linspace(0.0, 15.0, 151))):
            for x in xs:
                fz = set_fz * (1.0 + rng.uniform(-0.02, 0.02))
                v = 20.0 + rng.uniform(-0.2, 0.2)
                scale = 1.0 - 0.12 * (fz - 4000.0) / 4000.0
                row = dict(slip=0.0, alpha_deg=0.0, fz=fz, speed=v, fx='', fy='')
                if comp == 'fx':
                    row.update(slip=-x,
                               fx=-magic_formula(100 * x, 0.2, 1.6, 1.1 * scale * fz, 0.4))
                else:
                    row.update(alpha_deg=x, fy=-magic_formula(x, 0.25, 1.4, scale * fz, -0.2))
                rows.append(row)
    data = tmp_path / 'wander.csv'
    with open(data, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['slip', 'alpha_deg', 'fz', 'speed', 'fx', 'fy'])
        w.writeheader()
        w.writerows(rows)
    curves = fit_cli.read_csv_curves(str(data))
    assert sorted(c.component for c in curves) == ['fx'] * 3 + ['fy'] * 3
    code, out = run_fit(tmp_path, '--csv', str(data))
    assert code == 0
    tp = load_tyre(str(out))
    assert abs(tp.stiffness_reference_load - 4000.0) < 40.0
    for v in (tp.load_sensitivity, tp.stiffness_load_sensitivity_x,
              tp.stiffness_load_sensitivity_y):
        assert v == pytest.approx(-0.12, abs=0.01)


def test_the_reference_load_is_one_with_every_component(tmp_path):
    """Fx swept at 4 and 5.5 kN, Fy only at 5.5 kN: by default the block is fitted where
    both were measured (5.5 kN, though 4 kN is as near the loads' mean); told --fz 4000
    it fits Fx there and says that Fy, measured only elsewhere, was not fitted."""
    data = tmp_path / 'part.csv'
    with open(data, 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=['slip', 'alpha_deg', 'fz', 'speed', 'fx', 'fy'])
        w.writeheader()
        for fz in (4000.0, 5500.0):
            for s in np.linspace(0.0, 1.0, 101):
                w.writerow(dict(slip=-s, alpha_deg=0.0, fz=fz, speed=20.0, fy='',
                                fx=-magic_formula(100 * s, 0.2, 1.6, 1.1 * fz, 0.4)))
        for a in np.linspace(0.0, 15.0, 76):
            w.writerow(dict(slip=0.0, alpha_deg=a, fz=5500.0, speed=20.0, fx='',
                            fy=-magic_formula(a, 0.25, 1.4, 5500.0, -0.2)))
    code, out = run_fit(tmp_path, '--csv', str(data))
    assert code == 0
    tp = load_tyre(str(out))
    assert tp.stiffness_reference_load == 5500.0 and tp.mu_k_y != TyreParams().mu_k_y
    code, out = run_fit(tmp_path, '--csv', str(data), '--fz', '4000', name='at4k.yaml')
    assert code == 0
    tp = load_tyre(str(out))
    assert tp.stiffness_reference_load == 4000.0 and tp.mu_k_y == TyreParams().mu_k_y
    assert 'fy measured only at other loads than 4000 N: not fitted' in out.read_text()


def test_tir_fit_reports_the_file_at_other_loads_through_the_laws(tmp_path):
    """--tir adds the file's curves at 0.6 and 1.4 times the fit load to the report,
    marked (laws) and not fitted: their targets are the file's (the braking peak is the
    Magic Formula's D = (PDX1 + PDX2 dfz) Fz there, up to the small vertical shift), the
    prediction the block carried there by the written laws."""
    result = fit_cli.run(fit_cli.build_parser().parse_args(
        ['--tir', TIR61, '--output', str(tmp_path / 'unused.yaml')]))
    t = mf.load_tir(TIR61)
    rows = [(c, r) for c, r in zip(result.curves, result.report) if c.with_laws]
    assert sorted((c.component, round(c.load)) for c, _ in rows) == sorted(
        (comp, round(share * t.fnomin)) for comp in ('fx', 'fy') for share in (0.6, 1.4))
    for c, r in rows:
        assert r['curve'].endswith('(laws)')
        if c.component == 'fx':
            dfz = c.load / t.fnomin - 1.0
            d = (t.get('PDX1') + t.get('PDX2') * dfz) * c.load
            assert r['peak_target'] == pytest.approx(d, rel=0.01)
