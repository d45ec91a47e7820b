"""The documentation cannot drift from the code: the parameter reference is generated."""
import os

from lugre_estimator import paramdocs
from lugre_estimator.params import FilterTuning, TyreParams, VehicleParams, load_tuning, \
    load_tyre, load_vehicle


def test_parameter_reference_is_current(root):
    with open(os.path.join(root, 'docs', 'parameters.md'), encoding='utf-8') as f:
        assert f.read() == paramdocs.markdown(), 'run: python -m lugre_estimator.paramdocs ' \
                                                 '> docs/parameters.md'


def test_shipped_config_loads_to_the_defaults(root):
    path = os.path.join(root, 'config', 'mid_size_car.yaml')
    assert load_vehicle(path) == VehicleParams()
    assert load_tyre(path) == TyreParams()
    assert load_tuning(path) == FilterTuning()


def test_shipped_config_estimator_block_is_current(root):
    text = open(os.path.join(root, 'config', 'mid_size_car.yaml'), encoding='utf-8').read()
    assert paramdocs.estimator_block() in text, \
        'run: python -m lugre_estimator.paramdocs --config config/mid_size_car.yaml'


def test_shipped_config_documents_every_parameter(root):
    import dataclasses
    text = open(os.path.join(root, 'config', 'mid_size_car.yaml'), encoding='utf-8').read()
    for cls in (VehicleParams, TyreParams, FilterTuning):
        for f in dataclasses.fields(cls):
            assert f'      {f.name}: ' in text, f.name


def test_every_shipped_config_loads(root):
    for name in os.listdir(os.path.join(root, 'config')):
        path = os.path.join(root, 'config', name)
        load_vehicle(path), load_tyre(path), load_tuning(path)


def test_every_fault_row_names_a_test_that_exists(root):
    """docs/faults.md: no row without a test, and every test it names is real."""
    import re
    text = open(os.path.join(root, 'docs', 'faults.md'), encoding='utf-8').read()
    rows = [line for line in text.splitlines()
            if line.startswith('| ') and not line.startswith('| fault') and '---' not in line]
    assert len(rows) >= 20
    current = None
    for row in rows:
        cell = row.rstrip(' |').split('|')[-1]
        refs = re.findall(r'(test_\w+\.py)?::(test_\w+)', cell)
        assert refs or cell.strip().startswith('same'), row
        for f, n in refs:
            current = f or current
            src = open(os.path.join(root, 'test', current), encoding='utf-8').read()
            assert f'def {n}(' in src, (current, n)
