"""The README and the docs say what the code is: the generated parameter
tables (docs/nodes_and_parameters.md) are the schema's, the layout table
(docs/architecture.md) lists every module, the verbs, nodes and links shown
exist, no page holds history, and the README stays a front page."""
import re

from hfuzzy_nav.cli import build_parser
from hfuzzy_nav.reports.param_tables import BEGIN, render, tables
from hfuzzy_nav.ros import graph
from ros_harness import ROOT

README_PATH = ROOT / 'README.md'
README = README_PATH.read_text()
PARAMS_DOC = ROOT / 'docs' / 'nodes_and_parameters.md'
LAYOUT_DOC = ROOT / 'docs' / 'architecture.md'
PAGES = [README_PATH, *sorted((ROOT / 'docs').glob('*.md')), ROOT / 'bench' / 'README.md']
MAX_README_LINES = 200
MAX_PICTURE_BYTES = 100_000


def section(text, title):
    """The body of the `## title` section."""
    start = text.index(f'\n## {title}\n')
    end = text.find('\n## ', start + 1)
    return text[start:end if end >= 0 else None]


def first_column(text):
    return set(re.findall(r'^\| `([\w-]+)` \|', text, re.M))


def test_the_parameter_tables_are_the_schemas():
    text = PARAMS_DOC.read_text()
    assert render(text) == text, (
        'docs/nodes_and_parameters.md differs from the schema: run '
        '`hfuzzy-nav params --write`')


def test_a_changed_schema_would_be_caught(monkeypatch):
    from hfuzzy_nav.reports import param_tables
    text = PARAMS_DOC.read_text()
    monkeypatch.setattr(param_tables, 'robot_table', lambda: '| changed |')
    assert render(text) != text


def test_every_generated_table_has_one_place():
    marker = BEGIN.split('{name}')[0]
    for page in PAGES:
        text = page.read_text()
        if page == PARAMS_DOC:
            for name in tables():
                assert text.count(BEGIN.format(name=name)) == 1, name
        else:
            assert marker not in text, f'{page.name}: a generated table outside {PARAMS_DOC.name}'


def test_the_layout_table_lists_exactly_the_modules_of_the_tree():
    listed = set(re.findall(r'^\| `((?:hfuzzy_nav|sim_plant)/[\w/]+\.py)` \|',
                            LAYOUT_DOC.read_text(), re.M))
    actual = {str(p.relative_to(ROOT)) for package in ('hfuzzy_nav', 'sim_plant')
              for p in (ROOT / package).rglob('*.py') if p.name != '__init__.py'}
    assert listed == actual, f'missing: {sorted(actual - listed)}; gone: {sorted(listed - actual)}'


def parser_verbs():
    sub = build_parser()._subparsers._group_actions[0]
    bench = [a for a in sub.choices['bench']._actions
             if a.__class__.__name__ == '_SubParsersAction']
    return set(sub.choices), {v for a in bench for v in a.choices}


def test_every_command_the_pages_show_exists():
    commands, bench = parser_verbs()
    for page in PAGES:
        text = page.read_text()
        shown = set(re.findall(r'hfuzzy-nav ([a-z]+)', text))
        assert shown <= commands, f'{page.name}: {sorted(shown - commands)}'
        shown = set(re.findall(r'(?:hfuzzy-nav|scripts/)bench ([a-z]+)', text))
        assert shown <= bench, f'{page.name}: bench {sorted(shown - bench)}'


def test_the_readme_verb_table_lists_every_verb():
    commands, _ = parser_verbs()
    assert first_column(section(README, 'The command line')) == commands


def test_the_readme_node_table_lists_every_node():
    assert first_column(section(README, 'The node graph')) == {e.name for e in graph.NODES}


def test_the_readme_is_a_front_page():
    lines = README.count('\n')
    assert lines <= MAX_README_LINES, f'README.md has {lines} lines: move detail into docs/'
    pictures = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', README)
    assert len(pictures) == 1, pictures
    picture = ROOT / pictures[0]
    assert picture.is_file() and picture.stat().st_size < MAX_PICTURE_BYTES, picture


def slug(heading):
    """GitHub's anchor of a heading."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def anchors(path):
    return {slug(h) for h in re.findall(r'^#+ (.+)$', path.read_text(), re.M)}


def test_every_link_of_the_pages_resolves():
    broken = []
    for page in PAGES:
        for target in re.findall(r'\]\(([^)\s]+)\)', page.read_text()):
            if re.match(r'\w+://', target):
                continue
            file, _, anchor = target.partition('#')
            path = (page.parent / file).resolve() if file else page
            if not path.exists():
                broken.append(f'{page.name}: {target}: no such file')
            elif anchor and path.suffix == '.md' and anchor not in anchors(path):
                broken.append(f'{page.name}: {target}: no such heading')
    assert not broken, '\n'.join(broken)


def test_every_page_is_linked_from_the_readme():
    linked = {(ROOT / t.split('#')[0]).resolve()
              for t in re.findall(r'\]\(([^)#\s]+)', README)}
    unlinked = [p.name for p in PAGES[1:] if p.resolve() not in linked]
    assert not unlinked, unlinked


HISTORY = [
    (r'\bissues? #?\d+', 'an issue number'),
    (r'\bPR #?\d+', 'a pull request'),
    (r'\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b', 'a commit id'),
    (r'\bruns? \d+ (?:and|to) \d+\b|\brun \d+\b(?! (?:of|times))', 'a run number'),
    (r'\b(?:now fixed|no longer|used to|previously|the last stop|until now)\b', 'history'),
]


def test_no_page_holds_history():
    found = []
    for page in PAGES:
        for n, line in enumerate(page.read_text().splitlines(), 1):
            for pattern, what in HISTORY:
                m = re.search(pattern, line, re.I)
                if m:
                    found.append(f'{page.name}:{n}: {what}: {m.group(0)!r}')
    assert not found, 'a doc says what is true now (history is in git log):\n' + '\n'.join(found)
