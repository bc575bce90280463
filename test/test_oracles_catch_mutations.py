"""The oracle checks have teeth: each fails when the project's systems are
built from a config that differs from the one the oracle reads in a single
number or cell.

The engine or plant is loaded, through the project's own loaders, from a
copy of the config written under tmp_path with one change; the oracle reads
the original files. The check is the very function the oracle tests use
(fuzzy_oracle.assert_fuzzy_matches, test_plant_matches_equations.assert_plant_matches).
The unchanged copy passes the same check, so the copy itself changes nothing.
"""
import pytest
import yaml

from fuzzy_oracle import (CONFIG_DIR, SYSTEMS, assert_fuzzy_matches, oracle_system, read_preset,
                          read_rules, sample_inputs)
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.robot import load_robot
from test_plant_matches_equations import PROFILES, ROBOT_YAML, assert_plant_matches

PAPER = CONFIG_DIR / 'controllers' / 'paper.yaml'


def _dump(path, data):
    path.write_text(yaml.safe_dump(data, sort_keys=False))  # term order matters: keep it
    return path


def engine_from_copy(tmp_path, mutate=None):
    """The paper preset and its rules, copied under tmp_path, `mutate(preset,
    rules)` applied, loaded with hfuzzy_nav's load_preset."""
    preset = read_preset(PAPER)
    rules = read_rules(preset)
    if mutate is not None:
        mutate(preset, rules)
    preset['rules_file'] = str(_dump(tmp_path / 'rules.yaml', rules))
    return load_preset(str(_dump(tmp_path / 'preset.yaml', preset)))


def _system(preset, section):
    return preset.steering_system if section == 'steering' else preset.loop_system


def move_vertex(section, name, term, corner):
    """Move corner (0 left foot, 1 vertex, 2 right foot) of a middle term a third
    of the way towards the next corner inwards (a foot towards the vertex, the
    vertex towards the right foot): the terms stay ordered and covering."""
    towards = {0: 1, 1: 2, 2: 1}[corner]

    def mutate(preset, rules):
        abc = preset[section]['inputs'][name]['terms'][term]
        old = abc[corner]
        abc[corner] += (abc[towards] - abc[corner]) / 3.0
        assert abc[corner] != old
    return mutate


def change_cell(table, row, column, output):
    """Give one cell of a rule table the next term of `output` (cyclically)."""
    def mutate(preset, rules):
        section = next(s for s, t in SYSTEMS.items() if t == table)
        spec = preset[section]['outputs'][output]
        terms = list(spec['terms'] if 'terms' in spec else spec['centres'])
        tab = rules[table]
        col = tab['header'].index(column)
        o = tab['outputs'].index(output)
        cell = [t.strip() for t in str(tab['table'][row][col]).split(',')]
        new = terms[(terms.index(cell[o]) + 1) % len(terms)]
        assert new != cell[o]
        cell[o] = new
        tab['table'][row][col] = ', '.join(cell)
    return mutate


FUZZY_MUTATIONS = {
    'FS phi PS vertex': ('steering', move_vertex('steering', 'phi', 'PS', 1)),
    'FS d_e PM right foot': ('steering', move_vertex('steering', 'd_e', 'PM', 2)),
    'loops r PS vertex': ('velocity_loops', move_vertex('velocity_loops', 'r', 'PS', 1)),
    'loops theta ZE left foot': ('velocity_loops', move_vertex('velocity_loops', 'theta', 'ZE', 0)),
    'Table 1 cell PM/PS': ('velocity_loops', change_cell('velocity_loop', 'PM', 'PS', 'u')),
    'Table 2 cell PS/PM v_d': ('steering', change_cell('fuzzy_steering', 'PS', 'PM', 'v_d')),
    'Table 2 cell NM/PS w_d': ('steering', change_cell('fuzzy_steering', 'NM', 'PS', 'w_d')),
}


@pytest.mark.parametrize('section', list(SYSTEMS))
def test_the_unchanged_copy_passes_the_fuzzy_check(tmp_path, section):
    oracle = oracle_system(section, PAPER)
    assert_fuzzy_matches(_system(engine_from_copy(tmp_path), section), oracle,
                         *sample_inputs(oracle))


@pytest.mark.parametrize('mutation', list(FUZZY_MUTATIONS))
def test_the_fuzzy_check_fails_on_a_changed_config(tmp_path, mutation):
    section, mutate = FUZZY_MUTATIONS[mutation]
    oracle = oracle_system(section, PAPER)
    system = _system(engine_from_copy(tmp_path, mutate), section)
    with pytest.raises(AssertionError, match='differ by more than'):
        assert_fuzzy_matches(system, oracle, *sample_inputs(oracle))


def robot_copy(tmp_path, mutate=None):
    """config/robot.yaml copied under tmp_path with `mutate(data)` applied."""
    data = yaml.safe_load(ROBOT_YAML.read_text())
    if mutate is not None:
        mutate(data)
    return _dump(tmp_path / 'robot.yaml', data)


def scale(*keys, factor):
    def mutate(data):
        node = data
        for key in keys[:-1]:
            node = node[key]
        node[keys[-1]] *= factor
    return mutate


PLANT_MUTATIONS = {
    'I_c +10%': scale('body_inertia_kgm2', factor=1.10),
    'I_w x2': scale('wheel_axle_inertia_kgm2', factor=2.0),
    'I_m x3': scale('wheel_diameter_inertia_kgm2', factor=3.0),
    'left K_e +2%': scale('left_motor', 'back_emf_constant_Vs_per_rad', factor=1.02),
    'right R_a +5%': scale('right_motor', 'armature_resistance_ohm', factor=1.05),
}


def test_the_unchanged_copy_passes_the_plant_check(tmp_path):
    path = robot_copy(tmp_path)
    assert load_robot(path) == load_robot()
    for profile in PROFILES:
        assert_plant_matches(profile, path)


@pytest.mark.parametrize('mutation', list(PLANT_MUTATIONS))
def test_the_plant_check_fails_on_a_changed_config(tmp_path, mutation):
    path = robot_copy(tmp_path, PLANT_MUTATIONS[mutation])
    assert load_robot(path) != load_robot()
    for profile in PROFILES:
        with pytest.raises(AssertionError, match='differ beyond'):
            assert_plant_matches(profile, path)
