"""config/hfuzzy_nav.params.yaml holds only keys its nodes declare, with
values their schemas accept, and none of the keys a launcher sets per run."""
import pytest
import yaml

from hfuzzy_nav.core.scenarios import load_scenario
from hfuzzy_nav.ros import graph
from ros_harness import ROOT

SECTIONS = yaml.safe_load((ROOT / 'config' / 'hfuzzy_nav.params.yaml').read_text())


@pytest.mark.parametrize('section', sorted(SECTIONS))
def test_every_key_is_declared_by_its_node_and_valid(section):
    name = section.rsplit('/', 1)[-1]
    entry = graph.node(name)
    for key, value in SECTIONS[section]['ros__parameters'].items():
        param = entry.schema.by_name.get(key)
        assert param is not None, f'{section}: {key} is not a parameter of {name}'
        param.check(value, section, key)


def test_no_key_fights_a_launcher_argument():
    planned = {(n.name, k) for n in graph.plan(graph.GraphArgs(record='bags/x'),
                                                load_scenario('s_curve')) for k in n.parameters}
    for section, body in SECTIONS.items():
        name = section.rsplit('/', 1)[-1]
        for key in body['ros__parameters']:
            assert (name, key) not in planned, (section, key)
