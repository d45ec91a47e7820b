"""lugre-fit: LuGre tyre parameters from Magic Formula coefficients or measured curves.

    lugre-fit (--tir FILE | --mf B,C,D,E[;B,C,D,E[;B,C,D,E]] | --csv FILE)
              [--fz N] [--speed V[,V...]] [--base PARAMS.yaml] --output TYRE.yaml
              [--report REPORT.png] [--fit-shape] [--mz-weight W] [--max-rms R]

Section 5.3 of Velenis et al. 2005 made a tool: the steady-state expressions (35)-(36)
of the distributed LuGre model are fitted by bounded nonlinear least squares
(``scipy.optimize.least_squares``) to pure-braking Fx and pure-cornering Fy (and Mz)
curves. The longitudinal parameters (sigma0_x, mu_k_x, mu_s_x) follow Fx, the lateral
ones (sigma0_y, mu_k_y, mu_s_y) follow Fy and Mz, and the Stribeck velocity and exponent,
which the paper chose by trial and error, are fitted to all curves together; with
``--fit-shape`` so are the trapezoid's zeta_L/L and zeta_R/L (and the patch length L when
Mz is fitted: the forces alone see only sigma0 L). The curves are fitted at one load; how
friction and the slip stiffnesses change with load (the estimator's load laws) comes from
a ``.tir`` file's formulas, or from ``--csv`` points at several loads.

The output is a ROS 2 parameters file with a ``tyre`` block (the rest copied from
``--base`` when given) that the node, ``lugre-replay`` and ``lugre-curves`` read. The
fit report (RMS and peak errors per curve) is printed and written into the file's
header. A fit that fails - no peak in a curve, no convergence, an RMS error above
``--max-rms`` - writes nothing and exits with status 2.

No ROS import.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime
import math
import sys
from dataclasses import dataclass, field

import numpy as np
import yaml
from scipy.optimize import least_squares

from . import tyre as lugre
from .mf import SimpleMF, TirError, TirTyre, ignored_coefficients, load_tir
from .params import (NODE_NAME, ParameterError, TyreParams, load_tyre, load_yaml,
                     ros_parameters)

KMH60 = 60.0 / 3.6


class FitError(ValueError):
    """The fit cannot produce a trustworthy parameter set; the message says why."""


@dataclass
class Curve:
    """One target curve: a component along a sweep at one load and speed (INTERFACE signs)."""

    component: str                   # 'fx', 'fy' or 'mz'
    slip: np.ndarray
    alpha: np.ndarray                # rad
    speed: np.ndarray                # m/s
    fz: np.ndarray                   # N
    value: np.ndarray                # N, or N m for mz
    label: str = ''
    weight: float = 1.0
    nominal_load: float | None = None   # N, the sweep's set load (default: median of fz)
    with_laws: bool = False             # predicted through the set's load laws (not fitted)

    @property
    def load(self) -> float:
        """The sweep's load, N: what tells the curves of one load from another's."""
        return self.nominal_load if self.nominal_load is not None else float(
            np.median(self.fz))

    @property
    def x(self):
        """The sweep variable: |slip| for fx, slip angle in degrees otherwise."""
        return np.abs(self.slip) if self.component == 'fx' else np.degrees(np.abs(self.alpha))

    @property
    def scale(self):
        """The curve's peak of |value| / Fz (the normalisation of its residuals)."""
        return float(np.max(np.abs(self.value / self.fz)))

    def has_peak(self) -> bool:
        """True when |value| reaches its maximum inside the sweep: it falls after it, or
        it levels off there, holding it within 0.5 % over the last fifth of the sweep at
        least (a tyre whose locked friction is its peak, mu_s = mu_k: a brush model's
        full sliding). False while it still rises at the sweep's far end."""
        order = np.argsort(self.x)
        x, y = self.x[order], np.abs(self.value[order])
        i = int(np.argmax(y))
        if i < len(y) - 1 and y[-1] < 0.995 * y[i]:
            return True
        return bool(y[-1] > 0.0 and x[int(np.argmax(y >= 0.995 * y[i]))] <= 0.8 * x[-1])


@dataclass
class FitResult:
    params: TyreParams
    curves: list
    report: list                     # one dict per curve
    fitted: list                     # names of the fitted parameters
    notes: list = field(default_factory=list)
    cost: float = 0.0
    nfev: int = 0
    source: str = ''                 # what was fitted, for the report
    ignored: dict | None = None      # .tir coefficients not used, by reason


# --------------------------------------------------------------------------------------
# Targets
# --------------------------------------------------------------------------------------

def braking_slips(points: int = 201) -> np.ndarray:
    """A Magic Formula source's braking sweep, from 0 to a locked wheel (-1): five eighths
    of the points up to 40 % slip, the rest beyond. Anti-lock brakes hold a wheel at 5-20
    % slip on a dry road, where the estimator learns theta, and the road scaling
    (stribeck_road_scaling) reads a lower road's slips on the dry curve at the slip over
    the road's friction scale (a snow braking's 3-10 % at 10-33 %). Spread evenly, the
    points gave the sliding tail four fifths of the fit's weight: a brush-model tyre's
    fitted curve ran 3.3 % under it at an anti-lock braking's 8-10 % slip, and its
    own-tyre dry braking erred high (+0.050 to +0.067 over seeds 0-4; +0.032 to +0.045
    with this sweep). The Magic Formula cars' own-tyre runs move by less than 0.3 % of
    Fz; the PAC2002 file's fit at a road scale of 0.3 is 4.9 % of its peak off the
    file's (RMS, 0-100 % slip), 4.6 % with the even sweep."""
    near = (5 * points + 4) // 8
    return -np.concatenate([np.linspace(0.0, 0.4, near),
                            np.linspace(0.4, 1.0, points - near + 1)[1:]])


def _mf_curves(source, fz, speeds, alpha_max_deg=15.0, points=(201, 151)):
    """Pure-braking Fx and pure-cornering Fy (and Mz) curves from a Magic Formula source."""
    curves = []
    slip = braking_slips(points[0])
    for v in speeds:
        fx = _call(source.fx0, slip, fz)
        curves.append(Curve('fx', slip, np.zeros_like(slip), np.full_like(slip, v),
                            np.full_like(slip, fz), fx, f'Fx braking, v = {v:.3g} m/s'))
    has_fy = not isinstance(source, SimpleMF) or source.fy is not None
    has_mz = getattr(source, 'has_mz', False) if not isinstance(source, SimpleMF) else (
        source.mz is not None)
    if has_fy:
        amax = alpha_max_deg
        alpha = np.radians(np.linspace(0.0, amax, points[1]))
        fy = _call(source.fy0, alpha, fz)
        probe = Curve('fy', np.zeros_like(alpha), alpha, alpha, alpha, fy)
        if not probe.has_peak():       # a tyre peaking late: widen the sweep once
            amax = 2 * alpha_max_deg
            alpha = np.radians(np.linspace(0.0, amax, points[1]))
            fy = _call(source.fy0, alpha, fz)
        for v in speeds:
            curves.append(Curve('fy', np.zeros_like(alpha), alpha, np.full_like(alpha, v),
                                np.full_like(alpha, fz), fy, f'Fy cornering, v = {v:.3g} m/s'))
            if has_mz:
                mz = _call(source.mz0, alpha, fz)
                curves.append(Curve('mz', np.zeros_like(alpha), alpha, np.full_like(alpha, v),
                                    np.full_like(alpha, fz), mz,
                                    f'Mz cornering, v = {v:.3g} m/s'))
    for c in curves:
        if not np.all(np.isfinite(c.value)):
            raise FitError(f'the Magic Formula gives non-finite values for {c.label}: check '
                           'the coefficients')
    return curves


def _call(fn, x, fz):
    try:
        return np.asarray(fn(x, fz), dtype=float)
    except TypeError:
        return np.asarray(fn(x), dtype=float)


_CSV_ALIASES = {'alpha': 'alpha_rad', 'kappa': 'slip', 'v': 'speed', 'fn': 'fz',
                'load': 'fz'}


def read_csv_curves(path, fz=None, speed=None):
    """Measured points: columns slip, alpha_rad (or alpha_deg), fz, speed, fx, fy, mz.

    INTERFACE.md signs (braking slip < 0 with Fx < 0; alpha > 0 with Fy < 0). fz and speed
    may come from --fz/--speed instead of columns; empty cells are missing values. Points
    are grouped into curves by component, load and speed.
    """
    try:
        with open(path, newline='', encoding='utf-8-sig') as stream:
            rows = list(csv.reader(line for line in stream if not line.lstrip().startswith('#')))
    except OSError as exc:
        raise FitError(f'cannot read {path}: {exc.strerror}') from exc
    if len(rows) < 2:
        raise FitError(f'{path}: need a header row and data rows')
    header = [_CSV_ALIASES.get(h.strip().lower(), h.strip().lower()) for h in rows[0]]
    known = {'slip', 'alpha_rad', 'alpha_deg', 'fz', 'speed', 'fx', 'fy', 'mz'}
    unknown = [h for h in header if h not in known]
    if unknown:
        raise FitError(f'{path}: unknown column(s) {", ".join(unknown)} (known: '
                       f'{", ".join(sorted(known))})')
    if not {'fx', 'fy', 'mz'} & set(header):
        raise FitError(f'{path}: no fx, fy or mz column')
    cols = {h: [] for h in header}
    for lineno, row in enumerate(rows[1:], 2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise FitError(f'{path}:{lineno}: {len(row)} cells, header has {len(header)}')
        for h, cell in zip(header, row):
            cell = cell.strip()
            try:
                cols[h].append(float(cell) if cell else math.nan)
            except ValueError as exc:
                raise FitError(f'{path}:{lineno}: column {h}: {cell!r} is not a number') from exc
    n = len(next(iter(cols.values())))
    col = {h: np.asarray(v) for h, v in cols.items()}
    slip = col.get('slip', np.zeros(n))
    if 'alpha_rad' in col:
        alpha = col['alpha_rad']
    elif 'alpha_deg' in col:
        alpha = np.radians(col['alpha_deg'])
    else:
        alpha = np.zeros(n)
    for name, arr in (('slip', slip), ('alpha', alpha)):
        if np.any(~np.isfinite(arr)):
            raise FitError(f'{path}: column {name} has empty or non-finite cells')
    if np.any((slip < -1) | (slip >= 1)):
        raise FitError(f'{path}: slip must lie in [-1, 1)')
    if np.any(np.abs(alpha) >= np.pi / 2):
        raise FitError(f'{path}: |slip angle| must be < 90 deg (alpha_rad is in radians)')

    def column_or(name, given, flag):
        if name in col:
            arr = col[name]
            if given is not None:
                arr = np.where(np.isfinite(arr), arr, given)
        elif given is not None:
            arr = np.full(n, float(given))
        else:
            raise FitError(f'{path}: no {name} column: give {flag}')
        if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
            raise FitError(f'{path}: {name} must be > 0 in every row (or give {flag})')
        return arr

    fzs = column_or('fz', fz, '--fz')
    speeds = column_or('speed', speed, '--speed')
    # A rig's load and speed wander about their set points from point to point: points
    # within 5 % of load (and 5 % or 0.5 m/s of speed) are one sweep, each point fitted
    # at its own load and speed.
    load_of = _clusters(fzs, lambda v: 0.05 * v)
    speed_of = _clusters(speeds, lambda v: max(0.5, 0.05 * v))
    curves = []
    for comp in ('fx', 'fy', 'mz'):
        if comp not in col:
            continue
        ok = np.isfinite(col[comp])
        for kfz, kv in sorted(set(zip(load_of[ok], speed_of[ok]))):
            sel = ok & (load_of == kfz) & (speed_of == kv)
            if sel.sum() < 3:
                continue
            load = float(np.median(fzs[load_of == kfz]))     # over every component's points
            curves.append(Curve(comp, slip[sel], alpha[sel], speeds[sel], fzs[sel],
                                col[comp][sel], f'{comp.capitalize()} measured, Fz = '
                                f'{load:.5g} N, v = {float(np.median(speeds[sel])):.4g} m/s',
                                nominal_load=load))
    if not curves:
        raise FitError(f'{path}: no curve with at least 3 points')
    return curves


def _clusters(values, width):
    """Each value's cluster, an integer: sorted, a value more than width(start) above
    the start of the current cluster starts the next one."""
    order = np.argsort(values, kind='stable')
    out = np.empty(len(values), dtype=int)
    k, start = -1, 0.0
    for i in order:
        v = float(values[i])
        if k < 0 or v > start + width(start):
            k, start = k + 1, v
        out[i] = k
    return out


# --------------------------------------------------------------------------------------
# The fit
# --------------------------------------------------------------------------------------

# name, lower, upper (the fitted variable), how it maps to TyreParams. mu_s / mu_k up to 3:
# the steady-state LuGre curve falls past its peak with the slip velocity, and a Magic
# Formula's fall in slip at the fit speed can need more than the 2 once allowed (the
# sport tyre of the simulator ended at 2; at 3 the estimator's own-tyre braking went
# 3.3 -> 2.9 % (wet) and 3.5 -> 2.8 % (snow) on the Table 1 car, 6.1 -> 5.3 and 4.9 -> 3.9 %
# on the sport car, whose friction-drop coverage went 0.78 -> 0.95).
_SPECS = {
    'sigma0_x': (20.0, 20000.0), 'mu_k_x': (0.02, 3.0), 'ratio_x': (1.0, 3.0),
    'sigma0_y': (20.0, 20000.0), 'mu_k_y': (0.02, 3.0), 'ratio_y': (1.0, 3.0),
    'stribeck_velocity': (0.05, 200.0), 'stribeck_exponent': (0.2, 3.0),
    'zeta_l_over_l': (0.001, 0.45), 'zeta_r_over_l': (0.5, 0.99), 'patch_length': (0.03, 0.5),
}


def _predict(tp: TyreParams, c: Curve):
    theta = 1.0
    if c.with_laws:
        # the block carried to the sweep's load as the estimator carries it (a block
        # written without a reference load holds at the sweep's own: factors 1)
        tp, theta = lugre.at_load(tp, c.load, c.load)
    f = lugre.steady_state_slip(c.slip, c.alpha, c.speed, c.fz, tp, theta)
    return {'fx': f.fx, 'fy': f.fy, 'mz': f.mz}[c.component]


def _build(base: TyreParams, names, x) -> TyreParams:
    kw = {}
    values = dict(zip(names, x))
    for axis in ('x', 'y'):
        if f'mu_k_{axis}' in values:
            kw[f'mu_k_{axis}'] = values[f'mu_k_{axis}']
            kw[f'mu_s_{axis}'] = values[f'mu_k_{axis}'] * values[f'ratio_{axis}']
        if f'sigma0_{axis}' in values:
            kw[f'sigma0_{axis}'] = values[f'sigma0_{axis}']
    for key in ('stribeck_velocity', 'stribeck_exponent', 'zeta_l_over_l', 'zeta_r_over_l',
                'patch_length'):
        if key in values:
            kw[key] = values[key]
    tp = dataclasses.replace(base, **kw) if kw else base
    # keep the torsional stiffness on its documented default sigma0_y L / 12
    return dataclasses.replace(tp, sigma0_z=tp.sigma0_y * tp.patch_length / 12.0)


def _initial(base: TyreParams, curves, names):
    """Start from the base set, its friction and stiffness scaled to the target curves."""
    x = []
    scale = {}
    for axis, comp in (('x', 'fx'), ('y', 'fy')):
        cs = [c for c in curves if c.component == comp]
        if not cs:
            continue
        c = cs[0]
        pred = _predict(base, c)
        mu_ratio = c.scale / max(float(np.max(np.abs(pred / c.fz))), 1e-6)
        # initial slope: first points past zero
        order = np.argsort(c.x)
        j = order[1:4]
        slope_t = np.median(np.abs(c.value[j]) / np.maximum(c.x[j], 1e-9))
        slope_p = np.median(np.abs(pred[j]) / np.maximum(c.x[j], 1e-9))
        k_ratio = slope_t / slope_p if slope_p > 0 and np.isfinite(slope_t) else 1.0
        scale[axis] = (float(np.clip(mu_ratio, 0.1, 3.0)), float(np.clip(k_ratio, 0.1, 10.0)))
    for n in names:
        lo, hi = _SPECS[n]
        axis = n[-1]
        if n.startswith('mu_k_'):
            v = getattr(base, n) * scale.get(axis, (1, 1))[0]
        elif n.startswith('ratio_'):
            v = getattr(base, f'mu_s_{axis}') / getattr(base, f'mu_k_{axis}')
        elif n.startswith('sigma0_'):
            v = getattr(base, n) * scale.get(axis, (1, 1))[1]
        else:
            v = getattr(base, n)
        x.append(float(np.clip(v, lo * 1.0001, hi * 0.9999)))
    return np.array(x)


def _residuals(x, base, names, curves, peak_weight):
    try:
        tp = _build(base, names, x)
    except ParameterError:
        return np.full(sum(len(c.value) for c in curves) + len(curves), 1e3)
    out = []
    for c in curves:
        pred = _predict(tp, c)
        s = c.scale
        w = c.weight / math.sqrt(len(c.value))
        out.append(w * (pred - c.value) / (c.fz * s))
        if peak_weight and c.component in ('fx', 'fy') and c.has_peak():
            out.append(np.array([peak_weight * c.weight
                                 * (np.max(np.abs(pred / c.fz)) - s) / s]))
        else:
            out.append(np.zeros(1))
    r = np.concatenate(out)
    return np.where(np.isfinite(r), r, 1e3)


def curve_report(tp: TyreParams, c: Curve) -> dict:
    """RMS error over the target's peak, and the peaks, of one curve."""
    pred = _predict(tp, c)
    peak_t = float(np.max(np.abs(c.value)))
    peak_p = float(np.max(np.abs(pred)))
    order = np.argsort(c.x)
    return {
        'curve': c.label, 'component': c.component,
        'rms_over_peak': float(np.sqrt(np.mean((pred - c.value) ** 2)) / peak_t),
        'peak_target': peak_t, 'peak_fit': peak_p,
        'peak_error': (peak_p - peak_t) / peak_t,
        'at_target': float(c.x[order][np.argmax(np.abs(c.value[order]))]),
        'at_fit': float(c.x[order][np.argmax(np.abs(pred[order]))]),
    }


def fit(curves, base: TyreParams | None = None, fit_shape=False, peak_weight=1.0,
        max_rms=0.10) -> FitResult:
    """Fit LuGre parameters to target curves. Raises FitError when it cannot be trusted."""
    base = base or TyreParams()
    comps = {c.component for c in curves}
    notes = []
    names = []
    if 'fx' in comps:
        if not any(c.has_peak() for c in curves if c.component == 'fx'):
            raise FitError('the Fx curve has no peak inside its slip range (|Fx| is still '
                           'rising at the largest slip): mu_s_x and mu_k_x cannot be told '
                           'apart. Give data up to a locked wheel (slip -1).')
        names += ['sigma0_x', 'mu_k_x', 'ratio_x']
    else:
        notes.append('no Fx data: longitudinal parameters kept from the base set')
    if 'fy' in comps:
        if not any(c.has_peak() for c in curves if c.component == 'fy'):
            raise FitError('the Fy curve has no peak inside its slip-angle range (|Fy| is '
                           'still rising at the largest angle): mu_s_y and mu_k_y cannot be '
                           'told apart. Give data to larger slip angles.')
        names += ['sigma0_y', 'mu_k_y', 'ratio_y']
    elif 'mz' in comps:
        raise FitError('Mz data without Fy data: the lateral parameters need the lateral force')
    else:
        notes.append('no Fy data: lateral parameters kept from the base set')
    names += ['stribeck_velocity', 'stribeck_exponent']
    if fit_shape:
        names += ['zeta_l_over_l', 'zeta_r_over_l']
        if 'mz' in comps:
            names.append('patch_length')
        else:
            notes.append('patch length kept: without Mz the forces see only sigma0 * L')
    lo = np.array([_SPECS[n][0] for n in names])
    hi = np.array([_SPECS[n][1] for n in names])
    x0 = _initial(base, curves, names)
    best = None
    # a few starts in the Stribeck velocity: the one direction with local minima
    for vs in (None, 1.0, 10.0, 40.0):
        start = x0.copy()
        if vs is not None:
            start[names.index('stribeck_velocity')] = vs
        try:
            res = least_squares(_residuals, start, bounds=(lo, hi), x_scale='jac',
                                args=(base, names, curves, peak_weight), max_nfev=400,
                                diff_step=1e-4)
        except (ValueError, FloatingPointError) as exc:   # pragma: no cover - scipy guard
            notes.append(f'a start failed: {exc}')
            continue
        # a start that converged beats one cut off at max_nfev, whatever their costs
        if best is None or (res.status > 0, -res.cost) > (best.status > 0, -best.cost):
            best = res
    if best is None or best.status <= 0 or not np.all(np.isfinite(best.x)):
        why = 'no start converged' if best is None else best.message
        raise FitError(f'the least-squares fit did not converge ({why})')
    tp = _build(base, names, best.x)
    report = [curve_report(tp, c) for c in curves]
    at_bounds = [n for n, v, a, b in zip(names, best.x, lo, hi)
                 if (v - a) < 1e-3 * (b - a) or (b - v) < 1e-3 * (b - a)]
    for n in at_bounds:
        what = 'mu_s/mu_k' if n.startswith('ratio') else n
        notes.append(f'{what} ended at its bound ({_SPECS[n][0]:g}..{_SPECS[n][1]:g})')
    main = [r for r, c in zip(report, curves) if c.component != 'mz' and c.weight >= 1.0]
    worst = max(main or report, key=lambda r: r['rms_over_peak'])
    if worst['rms_over_peak'] > max_rms:
        raise FitError(f'the fit did not reach a usable parameter set: {worst["curve"]} has '
                       f'RMS error {worst["rms_over_peak"]:.3f} of its peak > --max-rms '
                       f'{max_rms:g}. The curve\'s shape may be beyond the LuGre model '
                       '(try --fit-shape), or the data inconsistent.')
    return FitResult(tp, curves, report, names, notes, float(best.cost), int(best.nfev))


# --------------------------------------------------------------------------------------
# Output
# --------------------------------------------------------------------------------------

def format_report(result: FitResult, source: str, ignored: dict | None = None) -> list[str]:
    width = max([37] + [len(r['curve']) for r in result.report])
    lines = [f'LuGre tyre parameters fitted by lugre-fit to {source}',
             f'on {datetime.date.today().isoformat()}; fitted: '
             f'{", ".join(n.replace("ratio_", "mu_s_") for n in result.fitted)}.',
             f'{"curve":<{width}s} RMS/peak   peak target     fit   error  '
             'at target   at fit']
    for r in result.report:
        unit = '' if r['component'] == 'fx' else ' deg'
        lines.append(f'{r["curve"]:<{width}s} {r["rms_over_peak"]:8.4f} '
                     f'{r["peak_target"]:13.1f} {r["peak_fit"]:7.1f} '
                     f'{100 * r["peak_error"]:+6.1f} %  '
                     f'{r["at_target"]:7.3f}{unit} {r["at_fit"]:7.3f}{unit}')
    for n in result.notes:
        lines.append(f'note: {n}')
    for reason, keys in (ignored or {}).items():
        shown = ', '.join(sorted(keys)[:12]) + (' ...' if len(keys) > 12 else '')
        lines.append(f'ignored ({reason}): {shown}')
    return lines


def write_params(path, tp: TyreParams, header_lines, base_path=None, node_name=NODE_NAME):
    document = {node_name: {'ros__parameters': {}}}
    if base_path:
        params = ros_parameters(load_yaml(base_path), node_name)
        document = {node_name: {'ros__parameters': params}}
    params = document[node_name]['ros__parameters']
    params['tyre'] = {k: (v if isinstance(v, str) else float(v))
                      for k, v in dataclasses.asdict(tp).items()}
    body = yaml.safe_dump(document, sort_keys=False)
    with open(path, 'w', encoding='utf-8') as out:
        for line in header_lines:
            out.write(f'# {line}\n')
        out.write(body)


def plot_report(path, result: FitResult, start: TyreParams | None = None):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    comps = [c for c in ('fx', 'fy', 'mz') if any(k.component == c for k in result.curves)]
    fig, axes = plt.subplots(1, len(comps), figsize=(4.3 * len(comps), 3.8),
                             constrained_layout=True, squeeze=False)
    titles = {'fx': ('|slip| [-]', '|Fx| [N]'), 'fy': ('slip angle [deg]', '|Fy| [N]'),
              'mz': ('slip angle [deg]', 'Mz [N m]')}
    for ax, comp in zip(axes[0], comps):
        for i, c in enumerate(k for k in result.curves if k.component == comp):
            order = np.argsort(c.x)
            sign = 1.0 if comp == 'mz' else -1.0 if np.mean(c.value) < 0 else 1.0
            colour = f'C{i}'
            ax.plot(c.x[order], sign * c.value[order], ls='none', marker='.', ms=3,
                    color=colour, label=f'target {c.label.split(", ", 1)[-1]}')
            ax.plot(c.x[order], sign * _predict(result.params, c)[order], color=colour,
                    lw=1.8, label='LuGre, by the load laws' if c.with_laws else 'LuGre fit')
            if start is not None and i == 0:
                ax.plot(c.x[order], sign * _predict(start, c)[order], color='0.5', lw=1,
                        ls=':', label='Table 2 (start)')
        ax.set_xlabel(titles[comp][0])
        ax.set_ylabel(titles[comp][1])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    rms = ', '.join(f'{r["component"]} {r["rms_over_peak"]:.3f}' for r in result.report)
    fig.suptitle(f'lugre-fit: RMS / peak {rms}', fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------

def build_parser():
    p = argparse.ArgumentParser(prog='lugre-fit', description=__doc__.split('\n\n')[1])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument('--tir', help='Magic Formula 5.2 (PAC2002) or 6.1/6.2 property file')
    src.add_argument('--mf', help='Table 1 form: B,C,D,E for Fx[;Fy[;Mz]] (Fx over slip in '
                     '%%, Fy and Mz over slip angle in deg, D in N or N m at --fz)')
    src.add_argument('--csv', help='measured points: slip, alpha_rad|alpha_deg, fz, speed, '
                     'fx, fy, mz columns (INTERFACE.md signs); points at several loads 10 %% '
                     'or more apart also give the load laws')
    p.add_argument('--fz', type=float, help='normal load, N (default: the file\'s FNOMIN; '
                   'with --csv, fills empty fz cells, and with points at several loads names '
                   'the one the block holds at, by default the one nearest their mean)')
    p.add_argument('--speed', help='travel speed(s) of the fit, m/s, comma-separated '
                   '(default: the file\'s LONGVL)')
    p.add_argument('--pressure', type=float, help='inflation pressure, Pa (default: the '
                   'file\'s INFLPRES, else NOMPRES)')
    p.add_argument('--base', help='parameters file whose other blocks (and non-fitted tyre '
                   'parameters) are kept in the output')
    p.add_argument('--output', required=True, help='parameters file to write')
    p.add_argument('--report', help='PNG with the fitted and target curves')
    p.add_argument('--fit-shape', action='store_true', help='also fit the trapezoid '
                   'zeta_L/L, zeta_R/L (and L with Mz)')
    p.add_argument('--mz-weight', type=float, default=0.1, help='weight of the aligning '
                   'moment curve relative to the forces (0: report only; default 0.1: '
                   'the forces matter most to the estimator, and the trapezoidal patch '
                   'cannot follow both)')
    p.add_argument('--band', default='none', help='extra speeds, m/s, comma-separated, '
                   'whose curves join the fit with --band-weight (default none). Fitted at '
                   'one speed the curve keeps its shape in slip at every speed, as a Magic '
                   'Formula\'s does (stribeck_reference_above 1); band speeds above it keep '
                   'the fixed-v_s LuGre model there (0), whose drift in speed they shape. '
                   'The weight is lowered until the --speed curves stay within '
                   'MAIN_TARGETS')
    p.add_argument('--band-weight', type=float, default=0.3, help='weight of the --band '
                   'curves relative to the --speed ones (default 0.3)')
    p.add_argument('--max-rms', type=float, default=0.10, help='largest force RMS error '
                   '(fraction of the peak) accepted; default 0.10')
    p.add_argument('--road-scaling', type=float, default=1.0, help='stribeck_road_scaling '
                   'written with the fit (default 1: the road\'s friction scale theta '
                   'stretches the curve in slip as it scales it, F(s; theta) = theta '
                   'F(s / theta; 1), as a Magic Formula tyre\'s friction scaling at constant '
                   'slip stiffness (LMUX) and a brush model\'s friction do; 0: Velenis et '
                   'al.\'s friction levels alone). The fit itself is at theta = 1, where it '
                   'does not act')
    p.add_argument('--relaxation-length-y', help='the tyre\'s lateral relaxation '
                   'length at small slip angles, m, written as tyre.relaxation_length_y, or '
                   '"file" for the .tir file\'s (PTY1, PTY2 at the fit load). Default: not '
                   'written (the --base file\'s or 0, the lumped model\'s own); --tir reports '
                   'the file\'s. It shapes the force\'s build-up in time, not the fitted '
                   'steady state (docs/fit.md: why it is not written by default)')
    return p


def _speeds(text):
    try:
        speeds = [float(s) for s in text.split(',') if s.strip()]
    except ValueError as exc:
        raise FitError(f'--speed {text!r}: not a comma-separated list of numbers') from exc
    if not speeds or any(not (s > 0 and math.isfinite(s)) for s in speeds):
        raise FitError(f'--speed {text!r}: speeds must be > 0 m/s')
    return speeds


#: At the fit's own speed(s): force RMS / peak of Fx and Fy, and the relative peak error,
#: that the speed band may not spoil (see --band).
MAIN_TARGETS = {'fx': 0.045, 'fy': 0.04, 'peak': 0.04}


def main_targets_met(result: FitResult) -> bool:
    for r, c in zip(result.report, result.curves):
        if c.label.endswith('(band)') or c.component == 'mz':
            continue
        if r['rms_over_peak'] > MAIN_TARGETS[c.component] or abs(r['peak_error']) > \
                MAIN_TARGETS['peak']:
            return False
    return True


def _band_curves(src, fz, speeds, args):
    if str(args.band).strip().lower() in ('none', '', '0'):
        return []
    if args.band_weight < 0:
        raise FitError('--band-weight must be >= 0')
    band = [v for v in _speeds(args.band) if all(abs(v - s) > 0.5 for s in speeds)]
    curves = _mf_curves(src, fz, band) if band else []
    for c in curves:
        c.weight = args.band_weight
        c.label += ' (band)'
    return curves


def _law(pairs, ref):
    """The slope c of v(Fz) / v(ref) = 1 + c (Fz / ref - 1), by least squares through the
    reference, from (Fz, v) pairs that include the reference load's."""
    v_ref = dict(pairs)[ref]
    d = np.array([fz / ref - 1.0 for fz, _ in pairs])
    y = np.array([v / v_ref - 1.0 for _, v in pairs])
    return float(np.sum(d * y) / np.sum(d * d))


def csv_reference_load(curves, fz=None) -> float | None:
    """The load a block fitted to points at several loads holds at: the one nearest
    ``fz`` (--fz; it must be one of them), else, among the loads at which every force
    component of the data was measured (all loads if none), the one nearest the loads'
    mean. None when the force curves span less than 10 % of load (one load, as far as
    laws go)."""
    loads = sorted({c.load for c in curves if c.component in ('fx', 'fy')})
    if len(loads) < 2 or loads[-1] < 1.1 * loads[0]:
        return None
    comps = {c.component for c in curves if c.component in ('fx', 'fy')}
    full = [f for f in loads
            if {c.component for c in curves if abs(c.load - f) < 0.5} >= comps]
    target = fz if fz is not None else float(np.mean(loads))
    ref = min(loads if fz is not None else (full or loads),
              key=lambda f: (abs(f - target), f))
    if fz is not None and abs(ref - fz) > 0.01 * fz:
        raise FitError(f'--fz {fz:g}: with points at several loads it names the load the '
                       'block holds at, and must be one of them ('
                       + ', '.join(f'{f:g}' for f in loads) + ' N)')
    return ref


def csv_load_laws(curves, ref: float):
    """The load laws of measured curves at several loads, about the load ``ref``, as
    --tir takes them from its file: friction's, the relative change of the peak |F|/Fz
    per relative change of load (mean of Fx and Fy where both are measured at several
    loads), and each slip stiffness's, that of the initial slope per unit load (a line
    through the origin of |F| / Fz over the points up to 30 % of the curve's peak, or
    the two of least slip if fewer are and those are below 60 %). Each load's curve is
    the one nearest the reference load's speed. Returns (friction or None, x or None,
    y or None, notes); None where the data cannot tell."""
    notes = []
    at_ref = [c for c in curves if abs(c.load - ref) < 0.5]
    v_ref = min(float(np.median(c.speed)) for c in at_ref) if at_ref else 0.0
    peaks, slopes = {}, {}
    for comp in ('fx', 'fy'):
        by_load = {}
        for c in curves:
            if c.component != comp:
                continue
            load = c.load
            key = round(load, 1)
            dv = abs(float(np.median(c.speed)) - v_ref)
            if key not in by_load or dv < by_load[key][0]:
                by_load[key] = (dv, load, c)
        if len(by_load) < 2 or round(ref, 1) not in by_load:
            if by_load:
                notes.append(f'{comp}: not measured at two loads including {ref:g} N: its '
                             'load laws not measured')
            continue
        pk, sl = [], []
        for _, load, c in by_load.values():
            if c.has_peak():
                pk.append((load, c.scale))
            x = np.abs(c.slip) if comp == 'fx' else np.abs(c.alpha)
            f = np.abs(c.value) / c.fz                # per unit load, point by point
            lin = (x > 0) & (f <= 0.3 * np.max(f))
            if np.count_nonzero(lin) < 2:
                # sparse near zero slip: the two smallest slips, if still below 60 %
                first = np.argsort(np.where(x > 0, x, np.inf))[:2]
                lin = np.zeros_like(lin)
                if np.all(x[first] > 0) and np.all(f[first] <= 0.6 * np.max(f)):
                    lin[first] = True
            if np.count_nonzero(lin) >= 2:
                sl.append((load, float(np.sum(x[lin] * f[lin]) / np.sum(x[lin] ** 2))))
        loads_pk = [f for f, _ in pk]
        if len(pk) >= 2 and any(abs(f - ref) < 0.5 for f in loads_pk):
            peaks[comp] = _law([(ref if abs(f - ref) < 0.5 else f, v) for f, v in pk], ref)
        else:
            notes.append(f'{comp}: fewer than two loads with a peak, or none at {ref:g} N: '
                         'its friction\'s load law not measured')
        if len(sl) >= 2 and any(abs(f - ref) < 0.5 for f, _ in sl):
            slopes[comp] = _law([(ref if abs(f - ref) < 0.5 else f, v) for f, v in sl], ref)
        else:
            notes.append(f'{comp}: fewer than two loads with two points below 60 % of the '
                         f'peak: its slip stiffness\'s load law not measured')
    friction = float(np.mean(list(peaks.values()))) if peaks else None
    return friction, slopes.get('fx'), slopes.get('fy'), notes


#: the shares of the fit load at which --tir reports the file's curves through the load laws
TIR_CHECK_LOADS = (0.6, 1.4)


def tir_load_sensitivity(src: TirTyre, fz: float) -> float:
    """The file's load sensitivity of friction about ``fz``: the relative change of the
    peak |Fx|/Fz (pure braking) and of the peak |Fy|/Fz (pure cornering) per relative
    change of load, from the curves at 0.8 and 1.2 fz, averaged over the two."""
    slip = -np.linspace(0.0, 1.0, 401)
    alpha = np.radians(np.linspace(0.0, 30.0, 301))
    out = []
    for curve, x in ((src.fx0, slip), (src.fy0, alpha)):
        peak = [np.max(np.abs(curve(x, f))) / f for f in (0.8 * fz, fz, 1.2 * fz)]
        out.append((peak[2] - peak[0]) / peak[1] / 0.4)
    return float(np.mean(out))


def tir_stiffness_load_sensitivity(src: TirTyre, fz: float) -> tuple[float, float]:
    """The file's load sensitivity of the slip stiffnesses about ``fz``, (x, y): the
    relative change of the longitudinal slip stiffness per unit load, dFx0/dkappa / Fz,
    and of the cornering stiffness per unit load, |dFy0/dalpha| / Fz, per relative change
    of load, from the slopes at zero slip (central, so the file's shifts drop out) at 0.8
    and 1.2 fz. Magic Formula 6.1 makes the first (PKX1-PKX3) nearly constant and the
    second fall with load (PKY1-PKY2: the cornering stiffness saturates)."""
    e = 1e-4
    out = []
    for curve in (src.fx0, src.fy0):
        k = [abs(float(curve(e, f) - curve(-e, f))) / (2 * e) / f
             for f in (0.8 * fz, fz, 1.2 * fz)]
        out.append((k[2] - k[0]) / k[1] / 0.4)
    return out[0], out[1]


def tir_radius_load_slope(src: TirTyre, fz: float) -> float | None:
    """The file's effective rolling radius against load about ``fz``, m/N, from Magic
    Formula 6.1's R_e = R_omega - (Fz0 / Cz) (DREFF atan(BREFF rho) + FREFF rho) with
    rho = Fz / Fz0: dR_e/dFz = -(DREFF BREFF / (1 + (BREFF rho)^2) + FREFF) / Cz. None
    when the file lacks VERTICAL_STIFFNESS, BREFF, DREFF or FREFF."""
    v = src.values
    need = ('VERTICAL_STIFFNESS', 'BREFF', 'DREFF', 'FREFF')
    if not all(isinstance(v.get(k), float) for k in need) or not v['VERTICAL_STIFFNESS'] > 0:
        return None
    cz, b, d, f = (float(v[k]) for k in need)
    rho = fz / (src.fnomin * src.get('LFZO', 1.0))
    return -(d * b / (1.0 + (b * rho) ** 2) + f) / cz


def _report_through_laws(result: FitResult, curves) -> None:
    """Add curves at other loads than the fit's to the report, not fitted: predicted with
    the block carried to their load by its load laws (Curve.with_laws)."""
    for c in curves:
        c.with_laws = True
        result.curves.append(c)
        result.report.append(curve_report(result.params, c))


def run(args) -> FitResult:
    base = load_tyre(args.base) if args.base else TyreParams()
    ignored = None
    csv_ref = None
    if args.fz is not None and not (args.fz > 0 and math.isfinite(args.fz)):
        raise FitError('--fz must be > 0')
    if args.mz_weight < 0:
        raise FitError('--mz-weight must be >= 0')
    if args.tir:
        src: TirTyre | SimpleMF = load_tir(args.tir, args.pressure)
        fz = args.fz if args.fz is not None else src.fnomin
        if args.speed:
            speeds = _speeds(args.speed)
        elif src.longvl:
            speeds = [src.longvl]
        else:
            speeds = [KMH60]
            src.notes.append('no LONGVL in the file: fitted at 60 km/h')
        curves = _mf_curves(src, fz, speeds) + _band_curves(src, fz, speeds, args)
        ignored = ignored_coefficients(src)
        source = f'{args.tir} ({src.version}) at Fz = {fz:g} N, v = ' + ', '.join(
            f'{v:.4g}' for v in speeds) + ' m/s'
        extra = list(src.notes)
    elif args.mf:
        src = SimpleMF.parse(args.mf)
        if args.fz is None or not args.speed:
            raise FitError('--mf needs --fz (the load the coefficients belong to) and --speed')
        speeds = _speeds(args.speed)
        curves = _mf_curves(src, args.fz, speeds) + _band_curves(src, args.fz, speeds, args)
        source = f'Magic Formula {args.mf} at Fz = {args.fz:g} N, v = ' + ', '.join(
            f'{v:.4g}' for v in speeds) + ' m/s'
        extra = []
    else:
        speed = _speeds(args.speed)[0] if args.speed else None
        curves = read_csv_curves(args.csv, args.fz, speed)
        source = f'{args.csv}'
        extra = []
        # Points at several loads: the block is fitted to the reference load's curves and
        # carried to the others by the load laws measured across them, as --tir does.
        csv_ref = csv_reference_load(curves, args.fz)
        if csv_ref is not None:
            csv_laws = csv_load_laws(curves, csv_ref)
            others = len({round(c.load, 1) for c in curves}) - 1
            missing = sorted({c.component for c in curves}
                             - {c.component for c in curves if abs(c.load - csv_ref) < 0.5})
            elsewhere = [c for c in curves if abs(c.load - csv_ref) >= 0.5
                         and c.component != 'mz']
            curves = [c for c in curves if abs(c.load - csv_ref) < 0.5]
            source += f' at Fz = {csv_ref:g} N ({others} other load(s) give the load laws)'
            extra += [f'{m} measured only at other loads than {csv_ref:g} N: not fitted (the '
                      'base set\'s parameters for it stay)' for m in missing]
    for c in curves:
        if c.component == 'mz':
            c.weight *= args.mz_weight
    # Below the lowest speed fitted (the band aside) nothing tells how the curve moves, and
    # a Magic Formula tyre's does not: the LuGre curve keeps there the shape in slip it has
    # at that speed (band speeds below it then see that curve too).
    main = [float(np.min(c.speed)) for c in curves if not c.label.endswith('(band)')]
    vref = float(f'{min(main):.4g}')
    if not 0.0 <= args.road_scaling <= 1.0:
        raise FitError(f'--road-scaling {args.road_scaling:g}: must be within [0, 1]')
    # Fitted at one speed (no curve, band or not, above it), nothing tells how the curve
    # moves above it either: it keeps its shape in slip at every speed, as the Magic
    # Formula's does (with a fixed Stribeck velocity it would peak 7-8 % lower at 25 m/s).
    # Curves at higher speeds are the user's word on how it moves there: the fixed-v_s
    # model above the lowest speed, which they then shape.
    above = 0.0 if any(float(np.max(c.speed)) > vref + 0.5 for c in curves) else 1.0
    base = dataclasses.replace(base, stribeck_reference_speed=vref,
                               stribeck_reference_above=above,
                               stribeck_road_scaling=args.road_scaling)
    tail = ', and above it too (stribeck_reference_above)' if above else ''
    extra.append(f'below {vref:.4g} m/s, the lowest speed fitted, the curve keeps its shape '
                 f'in slip (stribeck_reference_speed){tail}')
    if args.mz_weight == 0:
        fitted_curves = [c for c in curves if c.component != 'mz']
    else:
        fitted_curves = curves
    result = fit(fitted_curves, base, args.fit_shape, max_rms=args.max_rms)
    band = [c for c in fitted_curves if c.label.endswith('(band)')]
    weight = args.band_weight
    while band and weight > 0 and not main_targets_met(result):
        # the band must not cost the fit at the given speed its accuracy: halve its weight
        weight = weight / 2 if weight > args.band_weight / 8 else 0.0
        for c in band:
            c.weight = weight * (args.mz_weight if c.component == 'mz' else 1.0)
        result = fit(fitted_curves, base, args.fit_shape, max_rms=args.max_rms)
        result.notes.append(f'band weight lowered to {weight:g} to keep the curves at '
                            f'--speed within {MAIN_TARGETS}')
    if len(fitted_curves) != len(curves):
        result.curves = curves
        result.report = [curve_report(result.params, c) for c in curves]
        result.notes.append('Mz reported, not fitted (--mz-weight 0)')
    # Curves of one load: the block holds at that load (the friction's and the
    # stiffnesses' load factors are 1 there, tyre.stiffness_reference_load); --tir writes
    # it with the file's load laws below, and so does --csv with points at loads 10 % or
    # more apart (the reference load's curves fitted, above). Loads closer than that
    # name no one load.
    loads = {round(c.load, 1) for c in curves}
    if len(loads) == 1 and not args.tir:
        (fz_one,) = loads
        result.params = dataclasses.replace(result.params, stiffness_reference_load=fz_one)
        extra.append(f'the block holds at {fz_one:g} N, the load fitted at '
                     '(stiffness_reference_load)')
    if csv_ref is not None:
        ls, cx, cy, law_notes = csv_laws
        kw = {'stiffness_reference_load': float(csv_ref)}
        if ls is not None:
            kw['load_sensitivity'] = round(min(max(ls, -0.5), 0.5), 4)
            extra.append(f'load sensitivity of friction from the points at several loads: '
                         f'{kw["load_sensitivity"]:+.4f} (relative peak per relative load)')
        for axis, c in (('x', cx), ('y', cy)):
            if c is not None:
                kw[f'stiffness_load_sensitivity_{axis}'] = round(min(max(c, -0.9), 0.9), 4)
        if cx is not None or cy is not None:
            extra.append('load sensitivity of the slip stiffness from the points at several '
                         'loads: ' + ', '.join(
                             f'{kw[f"stiffness_load_sensitivity_{a}"]:+.4f} ({n})'
                             for a, n in (('x', 'longitudinal'), ('y', 'cornering'))
                             if f'stiffness_load_sensitivity_{a}' in kw)
                         + f', per relative load about {csv_ref:g} N')
        extra.extend(law_notes)
        result.params = dataclasses.replace(result.params, **kw)
        # The other loads' curves, reported (not fitted) as the estimator will have them:
        # the block carried there by the laws just measured.
        for c in elsewhere:
            c.label += ' (laws)'
        _report_through_laws(result, elsewhere)
    if args.tir:
        # The load sensitivity is the file's (the LuGre curves of one load cannot tell it).
        ls = min(max(tir_load_sensitivity(src, fz), -0.5), 0.5)
        result.params = dataclasses.replace(result.params, load_sensitivity=round(ls, 4))
        extra.append(f'load sensitivity of friction from the file: {ls:+.4f} '
                     '(relative peak per relative load, mean of Fx and Fy)')
        # So is that of the slip stiffnesses, about the load the fit holds at.
        cx, cy = (min(max(c, -0.9), 0.9) for c in tir_stiffness_load_sensitivity(src, fz))
        result.params = dataclasses.replace(
            result.params, stiffness_load_sensitivity_x=round(cx, 4),
            stiffness_load_sensitivity_y=round(cy, 4), stiffness_reference_load=float(fz))
        extra.append(f'load sensitivity of the slip stiffness from the file: {cx:+.4f} '
                     f'(longitudinal), {cy:+.4f} (cornering), per relative load about '
                     f'{fz:g} N')
        slope = tir_radius_load_slope(src, fz)
        if slope is not None:
            slope = min(max(slope, -1e-5), 1e-5)
            result.params = dataclasses.replace(result.params,
                                                radius_load_slope=float(f'{slope:.4g}'))
            extra.append(f'effective rolling radius against load from the file: {slope:.3e} '
                         'm/N')
        # The file's curves at lighter and heavier loads, reported (not fitted) through
        # those laws, as the estimator carries the block to a wheel's load: how far the
        # linear laws hold for this tyre.
        checks = []
        for share in TIR_CHECK_LOADS:
            try:
                at = _mf_curves(src, share * fz, speeds[:1])
            except FitError as exc:            # a report row must not fail the fit
                result.notes.append(f'no report at {share * fz:g} N: {exc}')
                continue
            for c in at:
                if c.component != 'mz':
                    c.nominal_load = share * fz
                    c.label += f', Fz = {share * fz:.5g} N (laws)'
                    checks.append(c)
        _report_through_laws(result, checks)
    sig = src.lateral_relaxation_length(fz) if args.tir else None
    given = args.relaxation_length_y
    if given is not None and given.strip().lower() == 'file':
        if sig is None:
            raise FitError('--relaxation-length-y file: ' + (
                'the file gives no lateral relaxation length (PTY1, PTY2)' if args.tir
                else 'only a .tir file (--tir) has one'))
        result.params = dataclasses.replace(result.params, relaxation_length_y=round(sig, 4))
        extra.append(f'lateral relaxation length from the file (PTY1, PTY2 at {fz:g} N): '
                     f'{sig:.4f} m')
    elif given is not None:
        try:
            value = float(given)
        except ValueError:
            raise FitError(f'--relaxation-length-y must be a length in m or "file", not '
                           f'{given!r}') from None
        result.params = dataclasses.replace(result.params, relaxation_length_y=value)
        extra.append(f'lateral relaxation length as given: {value:g} m')
    elif sig is not None:
        extra.append(f'the file\'s lateral relaxation length (PTY1, PTY2 at {fz:g} N) is '
                     f'{sig:.4f} m; not written (--relaxation-length-y file writes it)')
    result.notes[:0] = extra
    result.source = source
    result.ignored = ignored
    return result


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        result = run(args)
        lines = format_report(result, result.source, result.ignored)
        write_params(args.output, result.params, lines, args.base)
        if args.report:
            plot_report(args.report, result, TyreParams())
    except (FitError, TirError, ParameterError) as exc:
        print(f'lugre-fit: {exc}', file=sys.stderr)
        return 2
    for line in lines:
        print(line)
    print(f'wrote {args.output}' + (f' and {args.report}' if args.report else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
