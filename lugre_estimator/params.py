"""Typed parameter sets with their defaults: one table for the node, the replay and the tools.

Every field carries its unit and meaning in ``metadata['doc']`` (and a range in
``metadata['range']`` where one exists), so that the ROS node can declare the same
parameters with descriptors and the README tables can be generated from here.

The tyre defaults are Table 2 of Velenis et al. 2005 (the values identified against the
Magic Formula of Table 1); the torsional block is re-identified by fitting eq. (76) to
eq. (75) (see ``examples/fit_table3.py`` and docs/model.md).

No ROS import: the core stays usable without a ROS install.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import yaml

NODE_NAME = 'lugre_estimator'


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type or outside its valid range.

    The message always names the offending parameter, e.g. ``tyre.sigma0_x``.
    """


def _f(default: float, doc: str, lo: float | None = None, hi: float | None = None,
       lo_open: bool = False):
    """A float field with its documentation and valid range."""
    return field(default=default, metadata={'doc': doc, 'range': (lo, hi), 'lo_open': lo_open})


@dataclass(frozen=True)
class TyreParams:
    """LuGre tyre parameters (Velenis et al. 2005, eqs. (18)-(27), (37), (66)-(67)).

    Defaults: Table 2 for the force model; torsional block re-identified from (75)/(76).
    Friction coefficients are those of the reference road (road friction scale theta = 1).
    """

    sigma0_x: float = _f(555.0, 'Longitudinal bristle stiffness sigma_0x, 1/m (Table 2).', 0.0,
                         lo_open=True)
    sigma0_y: float = _f(470.0, 'Lateral bristle stiffness sigma_0y, 1/m (Table 2).', 0.0,
                         lo_open=True)
    sigma1_x: float = _f(0.0, 'Longitudinal bristle damping sigma_1x, s/m. Not given in Table 2; '
                         '0 keeps the identified steady state and adds no damping.', 0.0)
    sigma1_y: float = _f(0.0, 'Lateral bristle damping sigma_1y, s/m (see sigma1_x).', 0.0)
    sigma2_x: float = _f(0.0, 'Longitudinal viscous friction sigma_2x, s/m (Table 2: 0).', 0.0)
    sigma2_y: float = _f(0.0, 'Lateral viscous friction sigma_2y, s/m (Table 2: 0).', 0.0)
    mu_k_x: float = _f(0.7516, 'Longitudinal kinetic (Coulomb) friction coefficient mu_kx, '
                       '- (Table 2).', 0.0, lo_open=True)
    mu_k_y: float = _f(0.75, 'Lateral kinetic friction coefficient mu_ky, - (Table 2).', 0.0,
                       lo_open=True)
    mu_s_x: float = _f(1.35, 'Longitudinal static friction coefficient mu_sx >= mu_kx, - '
                       '(Table 2).', 0.0, lo_open=True)
    mu_s_y: float = _f(1.4, 'Lateral static friction coefficient mu_sy >= mu_ky, - (Table 2).',
                       0.0, lo_open=True)
    stribeck_velocity: float = _f(3.96, 'Stribeck velocity v_s of eq. (23), m/s (Table 2).', 0.0,
                                  lo_open=True)
    stribeck_exponent: float = _f(1.0, 'Stribeck exponent gamma of eq. (23), - (Table 2).', 0.0,
                                  lo_open=True)
    patch_length: float = _f(0.15, 'Contact patch length L, m (Table 2).', 0.0, lo_open=True)
    zeta_l_over_l: float = _f(0.02, 'End of the rising edge of the trapezoidal load, zeta_L/L, - '
                              '(eq. (37), Table 2). 0 < zeta_L/L < zeta_R/L < 1.', 0.0, 1.0,
                              lo_open=True)
    zeta_r_over_l: float = _f(0.77, 'Start of the falling edge of the trapezoidal load, '
                              'zeta_R/L, - (eq. (37), Table 2).', 0.0, 1.0, lo_open=True)
    mu_k_z: float = _f(0.1918, 'Kinetic torsional friction coefficient mu_kz of eq. (66b), - '
                       '(moment / (Fn L)); re-identified from eq. (75).', 0.0, lo_open=True)
    mu_s_z: float = _f(0.3521, 'Static torsional friction coefficient mu_sz >= mu_kz, - '
                       '(moment / (Fn L)); re-identified from eq. (75).', 0.0, lo_open=True)
    sigma0_z: float = _f(5.875, 'Torsional bristle stiffness sigma_0z, 1/rad: k_z = Fn L '
                         'sigma_0z; default sigma_0y L / 12, the uniform-patch value.', 0.0,
                         lo_open=True)
    sigma1_z: float = _f(0.0, 'Torsional bristle damping sigma_1z, s/rad.', 0.0)
    sigma2_z: float = _f(0.0, 'Torsional viscous friction sigma_2z, s/rad; re-identified as 0.',
                         0.0)
    spin_velocity: float = _f(80.53, 'Torsional Stribeck rate phi_dot_s of eq. (66b), rad/s; '
                              're-identified from eq. (75).', 0.0, lo_open=True)
    spin_exponent: float = _f(0.930, 'Torsional Stribeck exponent beta of eq. (66b), -; '
                              're-identified from eq. (75).', 0.0, lo_open=True)

    def __post_init__(self):
        validate(self, 'tyre')
        if self.mu_s_x < self.mu_k_x:
            raise ParameterError(f'tyre.mu_s_x = {self.mu_s_x} must be >= tyre.mu_k_x = '
                                 f'{self.mu_k_x} (static friction is at least kinetic)')
        if self.mu_s_y < self.mu_k_y:
            raise ParameterError(f'tyre.mu_s_y = {self.mu_s_y} must be >= tyre.mu_k_y = '
                                 f'{self.mu_k_y} (static friction is at least kinetic)')
        if self.mu_s_z < self.mu_k_z:
            raise ParameterError(f'tyre.mu_s_z = {self.mu_s_z} must be >= tyre.mu_k_z = '
                                 f'{self.mu_k_z}')
        if not self.zeta_l_over_l < self.zeta_r_over_l:
            raise ParameterError(f'tyre.zeta_l_over_l = {self.zeta_l_over_l} must be < '
                                 f'tyre.zeta_r_over_l = {self.zeta_r_over_l} (eq. (37))')
        if self.zeta_r_over_l >= 1.0:
            raise ParameterError(f'tyre.zeta_r_over_l = {self.zeta_r_over_l} must be < 1')


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle parameters of INTERFACE.md (the ``vehicle`` block)."""

    mass: float = _f(1500.0, 'Vehicle mass m, kg.', 0.0, lo_open=True)
    yaw_inertia: float = _f(2500.0, 'Yaw moment of inertia I_z about the CG, kg m^2.', 0.0,
                            lo_open=True)
    cg_to_front_axle: float = _f(1.2, 'Distance a from the CG to the front axle, m.', 0.0,
                                 lo_open=True)
    cg_to_rear_axle: float = _f(1.4, 'Distance b from the CG to the rear axle, m.', 0.0,
                                lo_open=True)
    track_front: float = _f(1.5, 'Front track width, m.', 0.0, lo_open=True)
    track_rear: float = _f(1.5, 'Rear track width, m.', 0.0, lo_open=True)
    cg_height: float = _f(0.5, 'Height of the CG above the ground, m.', 0.0)
    wheel_radius: float = _f(0.3, 'Effective rolling radius r, m.', 0.0, lo_open=True)
    wheel_inertia: float = _f(1.2, 'Spin inertia of one wheel with its share of driveline, '
                              'kg m^2.', 0.0, lo_open=True)
    steering_ratio: float = _f(1.0, 'Divides the steering input: 1 when the road-wheel angle is '
                               'sent, the steering-gear ratio when the hand-wheel angle is.', 0.0,
                               lo_open=True)

    def __post_init__(self):
        validate(self, 'vehicle')

    @property
    def wheelbase(self) -> float:
        """Wheelbase a + b, m."""
        return self.cg_to_front_axle + self.cg_to_rear_axle


def validate(obj: Any, prefix: str) -> None:
    """Check every float field of a parameter dataclass: a finite number inside its range."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f'{prefix}.{f.name}'
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{name} must be a number, got {value!r} '
                                 f'({type(value).__name__})')
        if not math.isfinite(value):
            raise ParameterError(f'{name} must be finite, got {value!r}')
        lo, hi = f.metadata.get('range', (None, None))
        lo_open = f.metadata.get('lo_open', False)
        if lo is not None and (value < lo or (lo_open and value == lo)):
            rel = '>' if lo_open else '>='
            raise ParameterError(f'{name} = {value!r} must be {rel} {lo} ({f.metadata["doc"]})')
        if hi is not None and value > hi:
            raise ParameterError(f'{name} = {value!r} must be <= {hi} ({f.metadata["doc"]})')


def from_mapping(cls, values: Mapping[str, Any] | None, prefix: str):
    """Build a parameter dataclass from a mapping, naming unknown or badly typed keys."""
    values = dict(values or {})
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ParameterError(f'unknown parameter {prefix}.{unknown[0]} (known: '
                             f'{", ".join(sorted(known))})')
    kwargs = {}
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{prefix}.{key} must be a number, got {value!r} '
                                 f'({type(value).__name__})')
        kwargs[key] = float(value)
    return cls(**kwargs)


def ros_parameters(document: Mapping[str, Any], node_name: str = NODE_NAME) -> dict:
    """Return the ``ros__parameters`` mapping of ``node_name`` (or ``/**``) in a params file."""
    if not isinstance(document, Mapping):
        raise ParameterError('a parameters file must be a mapping of node names')
    for key in (node_name, '/' + node_name, '/**'):
        block = document.get(key)
        if isinstance(block, Mapping) and 'ros__parameters' in block:
            params = block['ros__parameters']
            if not isinstance(params, Mapping):
                raise ParameterError(f'{key}.ros__parameters must be a mapping')
            return dict(params)
    raise ParameterError(f'no "{node_name}: ros__parameters:" block in the parameters file')


def load_yaml(path: str) -> dict:
    """Read a YAML file, turning syntax errors into a ParameterError naming the file."""
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except OSError as exc:
        raise ParameterError(f'cannot read parameters file {path}: {exc.strerror}') from exc
    except yaml.YAMLError as exc:
        raise ParameterError(f'parameters file {path} is not valid YAML: {exc}') from exc
    return document if document is not None else {}


def load_tyre(path: str | None, node_name: str = NODE_NAME) -> TyreParams:
    """Tyre parameters from a ROS 2 parameters file (Table 2 where the file is silent)."""
    if path is None:
        return TyreParams()
    params = ros_parameters(load_yaml(path), node_name)
    return from_mapping(TyreParams, params.get('tyre'), 'tyre')


def load_vehicle(path: str | None, node_name: str = NODE_NAME) -> VehicleParams:
    """Vehicle parameters from a ROS 2 parameters file (INTERFACE.md defaults elsewhere)."""
    if path is None:
        return VehicleParams()
    params = ros_parameters(load_yaml(path), node_name)
    return from_mapping(VehicleParams, params.get('vehicle'), 'vehicle')


def to_ros_yaml(tyre: TyreParams | None = None, vehicle: VehicleParams | None = None,
                node_name: str = NODE_NAME) -> str:
    """Serialise parameter sets as a ROS 2 parameters file."""
    params: dict[str, Any] = {}
    if vehicle is not None:
        params['vehicle'] = dataclasses.asdict(vehicle)
    if tyre is not None:
        params['tyre'] = dataclasses.asdict(tyre)
    return yaml.safe_dump({node_name: {'ros__parameters': params}}, sort_keys=False)
