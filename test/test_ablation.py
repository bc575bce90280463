"""bench ablation: the variants come from the presets (what enhanced.yaml sets
that differs from paper), each differs from its parent in exactly its
addition's keys, and the outputs are written."""
import json

from hfuzzy_nav.core.config import config_dir, load_yaml
from hfuzzy_nav.core.presets import load_preset
from hfuzzy_nav.core.schema import flatten
from hfuzzy_nav.studies import ablation as abl


def test_the_additions_are_the_keys_enhanced_sets_that_differ_from_paper():
    raw = load_yaml(config_dir() / 'controllers' / 'enhanced.yaml')
    assert raw.pop('extends') == 'paper.yaml'
    paper = load_preset('paper').values
    expected = {k for k, v in flatten(raw).items() if k not in abl.IGNORED and paper.get(k) != v}
    assert expected
    _, adds = abl.variants()
    keys = [k for _, ks in adds for k in ks]
    assert sorted(keys) == sorted(expected)              # each key in exactly one addition
    names = [name for name, _ in adds]
    assert len(set(names)) == len(names)
    grouped = dict(adds).get('integral gains')
    if grouped is not None:                               # the two loops' gains go together
        assert all('integral_gain' in k for k in grouped)


def test_each_variant_differs_from_its_parent_in_exactly_its_keys():
    vs, adds = abl.variants()
    assert len(vs) == 2 * len(adds) + 2 and len({v.name for v in vs}) == len(vs)
    parents = {'paper': load_preset('paper'), 'enhanced': load_preset('enhanced')}
    other = {'paper': 'enhanced', 'enhanced': 'paper'}
    for v in vs:
        parent = parents[v.parent]
        assert abl.differing_keys(parent, v.preset) == sorted(v.changes)
        for key, value in v.changes.items():              # the other preset's value
            assert value == parents[other[v.parent]].values[key]
    assert {tuple(sorted(v.changes)) for v in vs if v.changes} == \
        {tuple(sorted(ks)) for _, ks in adds}
    assert abl.differing_keys(vs[0].preset, parents['paper']) == []
    assert abl.differing_keys(vs[-1].preset, parents['enhanced']) == []


def test_the_outputs_are_written(tmp_path):
    scenario = tmp_path / 'short.yaml'
    scenario.write_text('description: a short line\nspeed_mps: 0.5\n'
                        'path:\n  - line: {length_m: 0.4}\nduration_s: 1.0\n')
    result = abl.ablation(scenarios=[str(scenario)], progress=False)
    names = [v['name'] for v in result['variants']]
    assert names[0] == 'paper' and names[-1] == 'enhanced' and len(names) == 10
    assert len(result['rows']) == len(names) * len(result['cases']) == 70
    abl.publish('ablation', result, abl.ablation_markdown(result), abl.ablation_plot,
                tmp_path / 'out')
    md = (tmp_path / 'out' / 'ablation.md').read_text()
    for n in names:
        assert f'| {n} |' in md
    for case in result['cases']:
        assert case in md
    data = json.loads((tmp_path / 'out' / 'ablation.json').read_text())
    assert set(data['means']) == set(result['cases'])
    assert all(set(m) == set(names) for m in data['means'].values())
    assert (tmp_path / 'out' / 'ablation.png').stat().st_size > 1000


def test_the_cli_has_the_command():
    from hfuzzy_nav.cli import build_parser
    args = build_parser().parse_args(['bench', 'ablation', '--out', 'x', '--json', 'y.json'])
    assert (args.bench_command, args.out, args.json) == ('ablation', 'x', 'y.json')
