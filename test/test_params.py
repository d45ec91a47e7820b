"""Parameters: Table 2 defaults, the ROS parameters file, errors that name the parameter."""
import dataclasses
import glob
import os

import pytest
import yaml

from lugre_estimator.params import (ParameterError, TyreParams, VehicleParams, load_params,
                                    load_tuning, load_tyre, load_vehicle, load_yaml,
                                    to_ros_yaml)

CONFIGS = sorted(glob.glob(os.path.join(os.path.dirname(__file__), '..', 'config', '*.yaml')))


def test_defaults_are_table2():
    tp = TyreParams()
    assert (tp.sigma0_x, tp.mu_k_x, tp.mu_s_x, tp.sigma2_x) == (555.0, 0.7516, 1.35, 0.0)
    assert (tp.sigma0_y, tp.mu_k_y, tp.mu_s_y, tp.stribeck_exponent) == (470.0, 0.75, 1.4, 1.0)
    assert (tp.patch_length, tp.zeta_l_over_l, tp.zeta_r_over_l, tp.stribeck_velocity) == \
        (0.15, 0.02, 0.77, 3.96)


def test_interface_vehicle_defaults():
    vp = VehicleParams()
    assert (vp.mass, vp.yaw_inertia, vp.cg_to_front_axle, vp.cg_to_rear_axle) == \
        (1500.0, 2500.0, 1.2, 1.4)
    assert (vp.track_front, vp.track_rear, vp.cg_height, vp.wheel_radius) == (1.5, 1.5, 0.5, 0.3)
    assert (vp.wheel_inertia, vp.steering_ratio) == (1.2, 1.0)


def write(tmp_path, text):
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    return str(path)


def test_vehicle_only_file_works(tmp_path):
    path = write(tmp_path, 'lugre_estimator:\n  ros__parameters:\n    vehicle:\n'
                           '      mass: 1800.0\n      wheel_radius: 0.31\n')
    assert load_tyre(path) == TyreParams()
    vp = load_vehicle(path)
    assert vp.mass == 1800.0 and vp.wheel_radius == 0.31 and vp.yaw_inertia == 2500.0


def test_round_trip_through_yaml(tmp_path):
    tp = dataclasses.replace(TyreParams(), sigma0_x=600.0, mu_k_x=0.6, mu_s_x=1.0)
    vp = dataclasses.replace(VehicleParams(), mass=1234.0)
    path = write(tmp_path, to_ros_yaml(tp, vp))
    assert load_tyre(path) == tp and load_vehicle(path) == vp


def test_wildcard_node_name(tmp_path):
    path = write(tmp_path, '/**:\n  ros__parameters:\n    tyre:\n      sigma0_y: 400\n')
    assert load_tyre(path).sigma0_y == 400.0


@pytest.mark.parametrize('block, needle', [
    ('tyre:\n      sigma0_x: -5.0', 'tyre.sigma0_x'),
    ('tyre:\n      mu_s_x: 0.5', 'tyre.mu_s_x'),
    ('tyre:\n      zeta_l_over_l: 0.8', 'tyre.zeta_l_over_l'),
    ('tyre:\n      zeta_r_over_l: 1.0', 'tyre.zeta_r_over_l'),
    ('tyre:\n      sigma0_y: "stiff"', 'tyre.sigma0_y'),
    ('tyre:\n      sigma0_y: .nan', 'tyre.sigma0_y'),
    ('tyre:\n      patch_lenght: 0.2', 'tyre.patch_lenght'),
    ('vehicle:\n      mass: 0.0', 'vehicle.mass'),
    ('vehicle:\n      wheel_radius: true', 'vehicle.wheel_radius'),
])
def test_invalid_values_name_the_parameter(tmp_path, block, needle):
    path = write(tmp_path, f'lugre_estimator:\n  ros__parameters:\n    {block}\n')
    with pytest.raises(ParameterError, match=needle.replace('.', r'\.')):
        load_tyre(path)
        load_vehicle(path)


def test_bad_files(tmp_path):
    with pytest.raises(ParameterError, match='cannot read'):
        load_tyre(str(tmp_path / 'missing.yaml'))
    with pytest.raises(ParameterError, match='not valid YAML'):
        load_tyre(write(tmp_path, 'a: [1, 2\n'))
    with pytest.raises(ParameterError, match='ros__parameters'):
        load_tyre(write(tmp_path, 'other_node:\n  ros__parameters: {}\n'))


@pytest.mark.parametrize('path', CONFIGS, ids=os.path.basename)
def test_shipped_files_read_alike_by_either_parser_and_in_one_read(path):
    """load_yaml's parser (libyaml where the wheel has it) against PyYAML's pure-Python
    safe loader on every shipped parameters file, and load_params (one read) against the
    three loaders."""
    with open(path, encoding='utf-8') as stream:
        assert load_yaml(path) == yaml.safe_load(stream)
    vehicle, tyre, tuning, params = load_params(path)
    assert (vehicle, tyre, tuning) == (load_vehicle(path), load_tyre(path), load_tuning(path))
    assert 'vehicle' in params


def test_direct_construction_is_validated():
    with pytest.raises(ParameterError, match='tyre.mu_s_y'):
        TyreParams(mu_s_y=0.5)
    with pytest.raises(ParameterError, match='tyre.stribeck_velocity'):
        TyreParams(stribeck_velocity=0.0)
