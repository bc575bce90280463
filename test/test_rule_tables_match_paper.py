"""config/rules/paper_rules.yaml holds Tables 1 and 2 of the paper, cell by cell."""
from hfuzzy_nav.core.config import config_dir, load_yaml
from hfuzzy_nav.core.rule_tables import load_tables

# Transcribed independently from the paper (digest section 6), rows top to bottom.
TABLE_1 = {  # theta_v \ r_v: ZE PS PB
    'PB': ['ZE', 'NM', 'NB'],
    'PM': ['ZE', 'PM', 'PB'],
    'ZE': ['ZE', 'PM', 'PB'],
    'NM': ['ZE', 'NM', 'NB'],
    'NB': ['ZE', 'NM', 'NB'],
}
TABLE_2 = {  # phi \ d_e: ZE PS PM PB, cells (v_d, w_d)
    'PB': [('ZE', 'ZE'), ('ZE', 'PS'), ('ZE', 'PM'), ('ZE', 'PB')],
    'PM': [('ZE', 'ZE'), ('PS', 'PB'), ('PS', 'PM'), ('PM', 'PM')],
    'PS': [('ZE', 'ZE'), ('PS', 'PM'), ('PM', 'PS'), ('PB', 'PS')],
    'ZE': [('ZE', 'ZE'), ('PS', 'ZE'), ('PM', 'ZE'), ('PB', 'ZE')],
    'NS': [('ZE', 'ZE'), ('PS', 'NM'), ('PM', 'NS'), ('PB', 'NS')],
    'NM': [('ZE', 'ZE'), ('PS', 'NB'), ('PS', 'NM'), ('PM', 'NM')],
    'NB': [('ZE', 'ZE'), ('ZE', 'NS'), ('ZE', 'NM'), ('ZE', 'NB')],
}


def tables():
    path = config_dir() / 'rules' / 'paper_rules.yaml'
    return load_tables(load_yaml(path), str(path))


def test_pflc_rule_table_matches_paper_table_1():
    t = tables()['velocity_loop']
    assert (t.rows, t.columns, t.outputs) == ('theta', 'r', ['u'])
    assert len(t.cells) == 15
    for row, cells in TABLE_1.items():
        for col, want in zip(['ZE', 'PS', 'PB'], cells):
            assert t.cells[(row, col)] == (want,), (row, col)


def test_fs_rule_table_matches_paper_table_2():
    t = tables()['fuzzy_steering']
    assert (t.rows, t.columns, t.outputs) == ('phi', 'd_e', ['v_d', 'w_d'])
    assert len(t.cells) == 28
    for row, cells in TABLE_2.items():
        for col, want in zip(['ZE', 'PS', 'PM', 'PB'], cells):
            assert t.cells[(row, col)] == want, (row, col)
