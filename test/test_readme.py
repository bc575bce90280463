"""The README says what the code is: its parameter tables are the schema's,
its layout table lists every module, and the commands it shows exist."""
import re

from hfuzzy_nav.cli import build_parser
from hfuzzy_nav.reports.param_tables import render, tables
from ros_harness import ROOT

README = (ROOT / 'README.md').read_text()


def test_the_parameter_tables_are_the_schemas():
    assert render(README) == README, 'README tables differ: run `hfuzzy-nav params --write`'


def test_a_changed_schema_would_be_caught(monkeypatch):
    from hfuzzy_nav.reports import param_tables
    monkeypatch.setattr(param_tables, 'robot_table', lambda: '| changed |')
    assert render(README) != README


def test_every_generated_table_has_its_place():
    for name in tables():
        assert f'hfuzzy-nav params --write`: {name} -->' in README, name


def test_the_layout_table_lists_exactly_the_modules_of_the_tree():
    listed = set(re.findall(r'^\| `((?:hfuzzy_nav|sim_plant)/[\w/]+\.py)` \|', README, re.M))
    actual = {str(p.relative_to(ROOT)) for package in ('hfuzzy_nav', 'sim_plant')
              for p in (ROOT / package).rglob('*.py') if p.name != '__init__.py'}
    assert listed == actual, f'missing: {sorted(actual - listed)}; gone: {sorted(listed - actual)}'


def test_every_command_the_readme_shows_exists():
    commands = set(build_parser()._subparsers._group_actions[0].choices)
    shown = set(re.findall(r'^hfuzzy-nav (\w+)', README, re.M))
    assert shown and shown <= commands, shown - commands
