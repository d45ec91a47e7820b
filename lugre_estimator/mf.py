"""Magic Formula tyre curves: the simple B, C, D, E form and MF 5.2 / 6.1 ``.tir`` files.

Only what ``lugre-fit`` needs: pure-slip longitudinal force Fx0(kappa), lateral force
Fy0(alpha) and aligning moment Mz0(alpha) at zero camber, zero turn slip, a given load
and inflation pressure. Formulas after Pacejka, *Tyre and Vehicle Dynamics* (3rd ed.,
ch. 4.3.2, eqs. (4.E9)-(4.E49)), which is MF 6.1; MF 5.2 (PAC2002) is the same at zero
camber except that it has no pressure terms (PPX*, PPY*, PPZ*) and fixes PKY4 = 2, which
is exactly what a 5.2 file gets here, where those coefficients are absent.

Results are returned in INTERFACE.md's signs whatever the file's axis system: braking
slip < 0 gives Fx < 0, a slip angle alpha > 0 (the wheel's velocity left of its heading)
gives Fy < 0, and the aligning moment at small alpha has the sign that turns the wheel
towards its velocity (> 0 for alpha > 0). The file's own sign convention is detected from
the sign of its cornering stiffness and undone.

No ROS import.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np


class TirError(ValueError):
    """A ``.tir`` file (or Magic Formula coefficients) cannot be used; the message says why."""


def magic_formula(x, b, c, d, e):
    """Bakker, Nyborg and Pacejka 1987: D sin(C atan(Bx - E (Bx - atan Bx)))."""
    bx = b * np.asarray(x, dtype=float)
    return d * np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))


@dataclass(frozen=True)
class SimpleMF:
    """Table 1 form of Velenis et al. 2005 (Bakker et al. 1987): one B, C, D, E set per curve.

    The abscissa is the slip in percent for Fx and the slip angle in degrees for Fy and Mz;
    D is in N (N m for Mz) at the load ``fz`` the coefficients belong to. Mz follows the
    table's SAE sign (D < 0 for a restoring moment) or the opposite: only the magnitude's
    shape and the restoring sense are used.
    """

    fx: tuple[float, float, float, float]
    fy: tuple[float, float, float, float] | None = None
    mz: tuple[float, float, float, float] | None = None

    @staticmethod
    def parse(text: str) -> 'SimpleMF':
        sets = [s for s in text.split(';')]
        if not 1 <= len(sets) <= 3:
            raise TirError(f'--mf takes one to three B,C,D,E sets separated by ";" (Fx;Fy;Mz), '
                           f'got {len(sets)}')
        parsed = []
        for name, s in zip(('Fx', 'Fy', 'Mz'), sets):
            if not s.strip():
                parsed.append(None)
                continue
            try:
                values = tuple(float(v) for v in s.split(','))
            except ValueError as exc:
                raise TirError(f'--mf {name} set {s!r}: not four numbers B,C,D,E') from exc
            if len(values) != 4 or not all(math.isfinite(v) for v in values):
                raise TirError(f'--mf {name} set {s!r}: need four finite numbers B,C,D,E')
            if name != 'Mz' and (values[0] <= 0 or values[1] <= 0 or values[2] <= 0):
                raise TirError(f'--mf {name} set {s!r}: B, C and D must be > 0')
            parsed.append(values)
        if parsed[0] is None:
            raise TirError('--mf needs at least the Fx set (B,C,D,E of the longitudinal force)')
        while len(parsed) < 3:
            parsed.append(None)
        return SimpleMF(*parsed)

    def fx0(self, kappa):
        """Fx (N) at signed slip kappa (braking < 0), INTERFACE.md sign."""
        k = np.asarray(kappa, dtype=float)
        return np.sign(k) * magic_formula(100.0 * np.abs(k), *self.fx)

    def fy0(self, alpha):
        """Fy (N) at slip angle alpha (rad): < 0 for alpha > 0."""
        a = np.asarray(alpha, dtype=float)
        return -np.sign(a) * magic_formula(np.degrees(np.abs(a)), *self.fy)

    def mz0(self, alpha):
        """Aligning moment (N m) at slip angle alpha (rad), restoring: > 0 at small alpha > 0."""
        a = np.asarray(alpha, dtype=float)
        m = magic_formula(np.degrees(np.abs(a)), *self.mz)
        small = magic_formula(1.0, *self.mz)
        return np.sign(a) * m * (1.0 if small >= 0 else -1.0)


# --------------------------------------------------------------------------------------
# .tir property files
# --------------------------------------------------------------------------------------

_LINE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*?)\s*$")
_LENGTH = {'meter': 1.0, 'meters': 1.0, 'metre': 1.0, 'm': 1.0, 'mm': 1e-3,
           'millimeter': 1e-3, 'millimeters': 1e-3, 'cm': 1e-2, 'centimeter': 1e-2,
           'km': 1e3}
_FORCE = {'newton': 1.0, 'newtons': 1.0, 'n': 1.0, 'kn': 1e3, 'kilonewton': 1e3}
_TIME = {'second': 1.0, 'seconds': 1.0, 's': 1.0, 'sec': 1.0, 'millisecond': 1e-3, 'ms': 1e-3,
         'hour': 3600.0, 'h': 3600.0}
_PRESSURE = {'pascal': 1.0, 'pa': 1.0, 'kpa': 1e3, 'kpascal': 1e3, 'bar': 1e5, 'mpa': 1e6,
             'psi': 6894.757}

#: Coefficients this module evaluates (at zero camber and turn slip).
USED_FX = ('PCX1', 'PDX1', 'PDX2', 'PEX1', 'PEX2', 'PEX3', 'PEX4', 'PKX1', 'PKX2', 'PKX3',
           'PHX1', 'PHX2', 'PVX1', 'PVX2', 'PPX1', 'PPX2', 'PPX3', 'PPX4',
           'LCX', 'LMUX', 'LEX', 'LKX', 'LHX', 'LVX')
USED_FY = ('PCY1', 'PDY1', 'PDY2', 'PEY1', 'PEY2', 'PEY3', 'PKY1', 'PKY2', 'PKY4',
           'PHY1', 'PHY2', 'PVY1', 'PVY2', 'PPY1', 'PPY2', 'PPY3', 'PPY4',
           'LCY', 'LMUY', 'LEY', 'LKY', 'LHY', 'LVY')
USED_MZ = ('QBZ1', 'QBZ2', 'QBZ3', 'QBZ9', 'QBZ10', 'QCZ1', 'QDZ1', 'QDZ2', 'QDZ6', 'QDZ7',
           'QEZ1', 'QEZ2', 'QEZ3', 'QEZ4', 'QHZ1', 'QHZ2', 'PPZ1', 'LTR', 'LRES')
USED_COMMON = ('FNOMIN', 'LONGVL', 'UNLOADED_RADIUS', 'INFLPRES', 'NOMPRES', 'LFZO', 'LFZ0',
               'FITTYP',
               'LAMU', 'FILE_VERSION',
               # the effective rolling radius against load (fit.tir_radius_load_slope)
               'BREFF', 'DREFF', 'FREFF', 'VERTICAL_STIFFNESS',
               # the lateral relaxation length (TirTyre.lateral_relaxation_length)
               'PTY1', 'PTY2', 'LSGAL')

#: Why the rest is not used, by name pattern (first match wins).
IGNORED_REASONS = (
    (r'^(PDX3|PKY3|PKY5|PKY6|PKY7|PHY3|PVY3|PVY4|PEY4|PEY5|PDY3|PPY5|QBZ4|QBZ5|QDZ3|QDZ4|QDZ8|'
     r'QDZ9|QDZ10|QDZ11|QEZ5|QHZ3|QHZ4|LGAX|LGAY|LGAZ|LKYC|LKZC)$',
     'camber terms (zero camber is assumed)'),
    (r'^(R[A-Z]X\d+|R[A-Z]Y\d+|LXAL|LYKA|LVYKA|SSZ\d+|LS)$',
     'combined-slip terms (the LuGre model combines slip by its own physics)'),
    (r'^(QSX\d+|LMX|LVMX|PPMX\d*)$', 'overturning moment (not modelled)'),
    (r'^(QSY\d+|LMY)$', 'rolling resistance (not modelled)'),
    (r'^(PTX\d+|PTY\d+|LSGKP|LSGAL|PCFX\d+|PCFY\d+|PCMX\d*|PCFZ\d*)$',
     'longitudinal relaxation and carcass stiffness (tyre.relaxation_length_x stays the '
     'lumped model\'s own: docs/fit.md)'),
    (r'^(PDXP\d+|PKYP\d+|PDYP\d+|PHYP\d+|PECP\d+|QDTP\d+|QCRP\d+|QBRP\d+|QDRP\d+|LMP)$',
     'turn-slip and parking terms (not in the Velenis model)'),
    (r'^(Q_|Q[A-Z]*\d*_|BREFF|DREFF|FREFF|Q_RE0|Q_V\d|Q_FZ\d|Q_FCX|Q_FCY|Q_FCY2|Q_CAM\d*|'
     r'Q_RA\d|Q_RB\d|Q_FCX\d*|Q_FCY\d*|VERTICAL_.*|BOTTOM_.*|MASS|IXX|IYY|IZZ|WIDTH|RIM_.*|'
     r'ASPECT_RATIO|LONGITUDINAL_STIFFNESS|LATERAL_STIFFNESS|YAW_STIFFNESS|.*_DAMPING|'
     r'.*_STIFFNESS|.*_RADIUS|KPUMIN|KPUMAX|ALPMIN|ALPMAX|CAMMIN|CAMMAX|FZMIN|FZMAX|'
     r'PRESMIN|PRESMAX|VXLOW)$',
     'vertical, structural and range data (not used by the steady-state fit)'),
)


def _to_number(raw: str):
    """A .tir value: number, quoted string or bare word. Comments start with $ or !."""
    text = raw.strip()
    if text.startswith("'"):
        end = text.find("'", 1)
        return (text[1:end] if end > 0 else text[1:]).strip()
    text = re.split(r'[$!]', text, maxsplit=1)[0].strip().rstrip(';').strip()
    try:
        return float(text.replace('D', 'E').replace('d', 'e'))
    except ValueError:
        return text


def read_tir(path: str) -> dict:
    """Parse a .tir file into ``{'sections': {SECTION: {KEY: value}}, 'values': {KEY: value}}``.

    Tolerates CRLF and CR line endings, tabs, ``$``/``!`` comments, quoted strings, Fortran
    ``D`` exponents, lower-case keys, and table blocks (``{fz ...}`` rows, skipped).
    """
    try:
        with open(path, 'rb') as stream:
            data = stream.read()
    except OSError as exc:
        raise TirError(f'cannot read {path}: {exc.strerror}') from exc
    try:
        text = data.decode('utf-8')
    except UnicodeDecodeError:
        text = data.decode('latin-1')
    sections: dict[str, dict] = {}
    values: dict[str, object] = {}
    current = ''
    for lineno, line in enumerate(text.replace('\r\n', '\n').replace('\r', '\n').split('\n'), 1):
        stripped = line.strip()
        if not stripped or stripped[0] in '$!{':
            continue
        if stripped.startswith('['):
            end = stripped.find(']')
            if end < 0:
                raise TirError(f'{path}:{lineno}: unterminated section header {stripped!r}')
            current = stripped[1:end].strip().upper()
            sections.setdefault(current, {})
            continue
        m = _LINE.match(line)
        if not m:
            continue          # table rows of [..._TABLE] sections, free text
        key, value = m.group(1).upper(), _to_number(m.group(2))
        sections.setdefault(current, {})[key] = value
        values[key] = value
    return {'sections': sections, 'values': values}


@dataclass
class TirTyre:
    """Pure-slip Magic Formula 5.2 / 6.1 curves of one .tir file, SI units, INTERFACE signs."""

    path: str
    values: dict
    sections: dict
    fnomin: float
    longvl: float | None
    unloaded_radius: float | None
    version: str
    pressure: float | None = None
    nominal_pressure: float | None = None
    notes: list = field(default_factory=list)
    has_mz: bool = False
    _sy: float = 1.0          # -1 when the file's cornering stiffness is positive
    _smz: float = 1.0

    def get(self, key: str, default: float = 0.0) -> float:
        v = self.values.get(key, default)
        return float(v) if isinstance(v, float) else float(default)

    # --- the load and pressure increments ---------------------------------------------
    def _dfz(self, fz):
        fz0 = self.fnomin * self.get('LFZO', 1.0)
        return fz0, (fz - fz0) / fz0

    def _dpi(self):
        if self.pressure is None or not self.nominal_pressure:
            return 0.0
        return (self.pressure - self.nominal_pressure) / self.nominal_pressure

    def _lmu_prime(self, lmu):
        amu = self.get('LAMU', 10.0) if 'LAMU' in self.values else 10.0
        return amu * lmu / (1.0 + (amu - 1.0) * lmu)

    # --- pure slip --------------------------------------------------------------------
    def fx0(self, kappa, fz=None):
        """Fx0 (N) at signed longitudinal slip kappa (braking < 0), (4.E9)-(4.E18)."""
        g = self.get
        fz = self.fnomin if fz is None else fz
        _, dfz = self._dfz(fz)
        dpi = self._dpi()
        k = np.asarray(kappa, dtype=float)
        lmux = g('LMUX', 1.0)
        cx = g('PCX1') * g('LCX', 1.0)
        mux = (g('PDX1') + g('PDX2') * dfz) * (1 + g('PPX3') * dpi + g('PPX4') * dpi ** 2) * lmux
        dx = mux * fz
        kx = (fz * (g('PKX1') + g('PKX2') * dfz) * math.exp(g('PKX3') * dfz)
              * (1 + g('PPX1') * dpi + g('PPX2') * dpi ** 2) * g('LKX', 1.0))
        bx = kx / (cx * dx + 1e-9 * np.sign(dx))
        shx = (g('PHX1') + g('PHX2') * dfz) * g('LHX', 1.0)
        svx = fz * (g('PVX1') + g('PVX2') * dfz) * g('LVX', 1.0) * self._lmu_prime(lmux)
        kk = k + shx
        ex = ((g('PEX1') + g('PEX2') * dfz + g('PEX3') * dfz ** 2)
              * (1 - g('PEX4') * np.sign(kk)) * g('LEX', 1.0))
        ex = np.minimum(ex, 1.0)
        bk = bx * kk
        return dx * np.sin(cx * np.arctan(bk - ex * (bk - np.arctan(bk)))) + svx

    def _fy0_parts(self, alpha, fz):
        g = self.get
        fz0, dfz = self._dfz(fz)
        dpi = self._dpi()
        a = np.tan(np.asarray(alpha, dtype=float))           # alpha* = tan(alpha)
        lmuy = g('LMUY', 1.0)
        cy = g('PCY1') * g('LCY', 1.0)
        muy = (g('PDY1') + g('PDY2') * dfz) * (1 + g('PPY3') * dpi + g('PPY4') * dpi ** 2) * lmuy
        dy = muy * fz
        pky4 = g('PKY4', 2.0) if 'PKY4' in self.values else 2.0
        kya = (g('PKY1') * fz0 * (1 + g('PPY1') * dpi)
               * math.sin(pky4 * math.atan(fz / (g('PKY2') * (1 + g('PPY2') * dpi) * fz0)))
               * g('LKY', 1.0))
        shy = (g('PHY1') + g('PHY2') * dfz) * g('LHY', 1.0)
        svy = fz * (g('PVY1') + g('PVY2') * dfz) * g('LVY', 1.0) * self._lmu_prime(lmuy)
        ay = a + shy
        ey = (g('PEY1') + g('PEY2') * dfz) * (1 - g('PEY3') * np.sign(ay)) * g('LEY', 1.0)
        ey = np.minimum(ey, 1.0)
        by = kya / (cy * dy + 1e-9 * np.sign(dy))
        ba = by * ay
        fy = dy * np.sin(cy * np.arctan(ba - ey * (ba - np.arctan(ba)))) + svy
        return fy, kya, shy, svy, by, cy, dfz, fz0, a

    def fy0_file(self, alpha, fz=None):
        """Fy0 (N) in the file's own sign convention, (4.E19)-(4.E30)."""
        fz = self.fnomin if fz is None else fz
        return self._fy0_parts(alpha, fz)[0]

    def fy0(self, alpha, fz=None):
        """Fy0 (N) at slip angle alpha (rad), INTERFACE sign (< 0 for alpha > 0)."""
        return self._sy * self.fy0_file(alpha, fz)

    def mz0_file(self, alpha, fz=None):
        """Mz0 = -t0 Fy0 + Mzr0 (N m), file sign, (4.E31)-(4.E49) at zero camber."""
        g = self.get
        fz = self.fnomin if fz is None else fz
        fy, kya, shy, svy, by, cy, dfz, fz0, a = self._fy0_parts(alpha, fz)
        dpi = self._dpi()
        alpha_r = np.arctan(a)                                 # the angle itself
        lmuy = g('LMUY', 1.0)
        r0 = self.unloaded_radius
        sht = g('QHZ1') + g('QHZ2') * dfz
        at = a + sht
        bt = (g('QBZ1') + g('QBZ2') * dfz + g('QBZ3') * dfz ** 2) * g('LKY', 1.0) / lmuy
        ct = g('QCZ1')
        dt = (fz * (r0 / fz0) * (g('QDZ1') + g('QDZ2') * dfz) * (1 - g('PPZ1') * dpi)
              * g('LTR', 1.0))
        et = (g('QEZ1') + g('QEZ2') * dfz + g('QEZ3') * dfz ** 2) * (
            1 + g('QEZ4') * (2 / np.pi) * np.arctan(bt * ct * at))
        et = np.minimum(et, 1.0)
        bta = bt * at
        t0 = dt * np.cos(ct * np.arctan(bta - et * (bta - np.arctan(bta)))) * np.cos(alpha_r)
        shf = shy + (svy / kya if kya != 0 else 0.0)
        ar = a + shf
        br = g('QBZ9') * g('LKY', 1.0) / lmuy + g('QBZ10') * by * cy
        dr = fz * r0 * (g('QDZ6') + g('QDZ7') * dfz) * g('LRES', 1.0) * lmuy * np.cos(alpha_r)
        mzr = dr * np.cos(np.arctan(br * ar)) * np.cos(alpha_r)
        return -t0 * fy + mzr

    def mz0(self, alpha, fz=None):
        """Aligning moment (N m), INTERFACE sign: restoring, > 0 at small alpha > 0."""
        return self._smz * self.mz0_file(alpha, fz)

    def lateral_relaxation_length(self, fz=None) -> float | None:
        """The lateral relaxation length at zero camber (m) at the load ``fz`` (default
        FNOMIN), Magic Formula 5.2's sigma_alpha = PTY1 sin(2 atan(Fz / (PTY2 Fz0'))) R0
        LSGAL (Fz0' = FNOMIN LFZO). None when the file lacks PTY1, PTY2 or the unloaded
        radius, or they give no positive length (Magic Formula 6.x files without them
        take it from the carcass stiffness, which this reader does not)."""
        g = self.get
        if not all(isinstance(self.values.get(k), float) for k in ('PTY1', 'PTY2')):
            return None
        fz = self.fnomin if fz is None else fz
        fz0, _ = self._dfz(fz)
        r0 = self.unloaded_radius
        if not r0 or g('PTY2') == 0.0:
            return None
        s = g('PTY1') * math.sin(2.0 * math.atan(fz / (g('PTY2') * fz0))) * r0 * g('LSGAL', 1.0)
        return s if s > 0.0 and math.isfinite(s) else None


_REQUIRED = {'FNOMIN': 'the nominal load', 'PCX1': 'the Fx shape factor',
             'PDX1': 'the Fx peak friction', 'PKX1': 'the longitudinal slip stiffness',
             'PCY1': 'the Fy shape factor', 'PDY1': 'the Fy peak friction',
             'PKY1': 'the cornering stiffness', 'PKY2': 'the load of peak cornering stiffness'}


def _unit(sections, name, table, default):
    units = sections.get('UNITS', {})
    raw = units.get(name)
    if raw is None:
        return 1.0
    key = str(raw).strip().lower()
    if key not in table:
        raise TirError(f'[UNITS] {name} = {raw!r} is not supported (supported: '
                       f'{", ".join(sorted(table))}); convert the file to {default}')
    return table[key]


def load_tir(path: str, pressure: float | None = None) -> TirTyre:
    """Read a Magic Formula 5.2 (PAC2002) or 6.1/6.2 .tir file; errors name what is wrong."""
    parsed = read_tir(path)
    values, sections = parsed['values'], parsed['sections']
    if 'LONGITUDINAL_COEFFICIENTS' not in sections and 'PCX1' not in values:
        raise TirError(f'{path}: no [LONGITUDINAL_COEFFICIENTS] section and no PCX1: not a '
                       'Magic Formula property file (.tir)?')
    missing = [k for k in _REQUIRED if not isinstance(values.get(k), float)]
    if missing:
        what = ', '.join(f'{k} ({_REQUIRED[k]})' for k in missing)
        raise TirError(f'{path}: missing or non-numeric {what}')
    length = _unit(sections, 'LENGTH', _LENGTH, 'meter')
    force = _unit(sections, 'FORCE', _FORCE, 'newton')
    time = _unit(sections, 'TIME', _TIME, 'second')
    pres_unit = _unit(sections, 'PRESSURE', _PRESSURE, 'pascal')
    angle = str(sections.get('UNITS', {}).get('ANGLE', 'radian')).strip().lower()
    if angle not in ('radian', 'radians', 'rad'):
        raise TirError(f'{path}: [UNITS] ANGLE = {angle!r}: only radians are supported')
    v = dict(values)
    if 'LFZO' not in v and isinstance(v.get('LFZ0'), float):
        v['LFZO'] = v['LFZ0']          # written with a zero in some files
    fitttyp = v.get('FITTYP')
    fmt = str(v.get('PROPERTY_FILE_FORMAT', '')).upper()
    if isinstance(fitttyp, float):
        version = {5.0: 'MF 5.0', 6.0: 'MF 5.2 (PAC2002)', 21.0: 'MF 5.2', 52.0: 'MF 5.2',
                   61.0: 'MF 6.1', 62.0: 'MF 6.2'}.get(fitttyp, f'FITTYP {fitttyp:g}')
    else:
        version = fmt or 'unknown version'
    notes = []
    fnomin = v['FNOMIN'] * force
    if not fnomin > 0:
        raise TirError(f'{path}: FNOMIN = {v["FNOMIN"]} must be > 0')
    longvl = v.get('LONGVL')
    longvl = longvl * length / time if isinstance(longvl, float) and longvl > 0 else None
    r0 = v.get('UNLOADED_RADIUS')
    r0 = r0 * length if isinstance(r0, float) and r0 > 0 else None
    p_nom = v.get('NOMPRES')
    p_nom = p_nom * pres_unit if isinstance(p_nom, float) and p_nom > 0 else None
    if pressure is None:
        p_inf = v.get('INFLPRES')
        pressure = p_inf * pres_unit if isinstance(p_inf, float) and p_inf > 0 else p_nom
    if any(k.startswith('PP') for k in v) and p_nom is None:
        notes.append('pressure coefficients present but NOMPRES missing: evaluated at the '
                     'nominal pressure')
    tyre = TirTyre(path=path, values=v, sections=sections, fnomin=fnomin, longvl=longvl,
                   unloaded_radius=r0, version=version, pressure=pressure,
                   nominal_pressure=p_nom, notes=notes)
    mz_keys = ('QBZ1', 'QCZ1', 'QDZ1')
    tyre.has_mz = r0 is not None and all(isinstance(v.get(k), float) for k in mz_keys)
    if not tyre.has_mz:
        why = 'UNLOADED_RADIUS' if r0 is None else '/'.join(
            k for k in mz_keys if not isinstance(v.get(k), float))
        notes.append(f'aligning moment not used: {why} missing')
    # The file's lateral sign convention: ISO/TYDEX W-axis files have a negative cornering
    # stiffness (Fy < 0 for alpha > 0), as INTERFACE.md; others are flipped.
    small = np.radians(1.0)
    fy_small = float(tyre.fy0_file(small) - tyre.fy0_file(-small))
    if not np.isfinite(fy_small) or fy_small == 0:
        raise TirError(f'{path}: the lateral force has no slope at zero slip angle '
                       '(check PKY1, PKY2, PCY1, PDY1)')
    tyre._sy = -1.0 if fy_small > 0 else 1.0
    if tyre.has_mz:
        mz_small = float(tyre.mz0_file(small) - tyre.mz0_file(-small))
        tyre._smz = tyre._sy if mz_small * tyre._sy >= 0 else -tyre._sy
        if mz_small * tyre._sy < 0:
            notes.append('the aligning moment has the same sign as the lateral force at small '
                         'slip angles (not restoring); taken as restoring')
    kx = float(tyre.fx0(1e-4) - tyre.fx0(-1e-4))
    if not np.isfinite(kx) or kx <= 0:
        raise TirError(f'{path}: the longitudinal force does not rise with slip at zero slip '
                       '(check PKX1, PCX1, PDX1)')
    return tyre


def ignored_coefficients(tyre: TirTyre) -> dict[str, list[str]]:
    """Numeric coefficients of the file that the fit does not use, grouped by reason."""
    used = set(USED_FX + USED_FY + USED_COMMON)
    if tyre.has_mz:
        used |= set(USED_MZ)
    groups: dict[str, list[str]] = {}
    for key, value in tyre.values.items():
        if key in used or not isinstance(value, float):
            continue
        if value == 0.0 and not key.startswith('L'):
            continue                                  # a zero coefficient changes nothing
        if key.startswith('L') and value == 1.0:
            continue                                  # a unit scaling factor changes nothing
        reason = 'not used'
        for pattern, why in IGNORED_REASONS:
            if re.match(pattern, key):
                reason = why
                break
        if not tyre.has_mz and key in USED_MZ:
            reason = 'aligning moment (incomplete in this file)'
        groups.setdefault(reason, []).append(key)
    return groups
