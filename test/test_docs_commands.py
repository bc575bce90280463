"""Every shell command in a code block of README.md, docs/*.md and
bench/README.md is one a reader can type as shown.

- `hfuzzy-nav ...` parses with the real parser, and every file it reads
  exists in the tree or is written by a command before it on the same page
  (`--record`, `--out`, `--json`, ...); built-in scenario and preset names
  exist.
- `scripts/...` exist and are executable; `scripts/bench` takes its
  arguments as `hfuzzy-nav bench` does; the files `scripts/test` is given
  exist.
- What needs a live ROS 2 stack, a robot or a cluster is in LIVE, a short
  list checked both ways (every entry is still shown), and checked as far as
  the tree can: the executables `ros2 run` starts, the launch files and
  their arguments, the node parameters set, the package built.
- The cheap ones really run, in this process (no DDS, no child process):
  every `sim`, `plant`, `surface` and `params` a page shows whose inputs are
  in the tree, and `--help` of every verb.
"""
import contextlib
import io
import os
import re
import shlex
from dataclasses import fields
from pathlib import Path

import pytest

from hfuzzy_nav.cli import build_parser, main
from hfuzzy_nav.ros import graph
from ros_harness import ROOT

PAGES = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md')), ROOT / 'bench' / 'README.md']
SHELL = {'sh', 'bash', 'shell', 'console'}
FENCE = re.compile(r'^([ \t]*)```([\w-]*)[ \t]*\n(.*?)^\1```[ \t]*$', re.M | re.S)

# Commands that need a live ROS 2 install, a robot or a Dask cluster: shown,
# not run. Each must still be on a page (test_every_live_command_is_still_shown).
LIVE = {
    'source /opt/ros/jazzy/setup.bash',
    'rosdep install --from-paths src --ignore-src -y',
    'pip install mcap mcap-ros2-support rosbags optuna dask[distributed]',
    'colcon build --packages-select hfuzzy_nav',
    'source install/setup.bash',
    'ros2 run hfuzzy_nav odometry --ros-args -r __ns:=/robot1',
    'ros2 param set /fuzzy_steering mode velocity',
    'ros2 lifecycle set /fuzzy_steering configure',
    'ros2 launch hfuzzy_nav robot.launch.py wheel_radius_m:=0.05 half_track_m:=0.15 '
    'supply_voltage_V:=12.0 left_joint:=left_wheel_joint right_joint:=right_wheel_joint '
    'managed:=true controller:=enhanced',
    'ros2 run hfuzzy_nav fuzzy_steering --ros-args -p cmd_vel_stamped:=true '
    '-r cmd_vel:=/diff_drive_controller/cmd_vel -r odom:=/diff_drive_controller/odom',
    'ros2 launch hfuzzy_nav sim.launch.py scenario:=velocity_profile controller:=enhanced',
    'ros2 bag record /odom /cmd_vel /joint_states /tf',
    'ros2 bag info bags/run1',
    'dask scheduler --port 8786',
    'dask worker tcp://HOST:8786 --nworkers 2 --nthreads 1',
}
# Options whose value is a file or directory the command reads, and those it writes.
READS = {'scenario', 'scenarios', 'eval_scenarios', 'controller', 'robot', 'params', 'voltages',
         'bag', 'readme'}
WRITES = {'json', 'csv', 'out', 'plots', 'record', 'log_dir'}
NAMED = {'scenario': 'scenarios', 'scenarios': 'scenarios', 'eval_scenarios': 'scenarios',
         'controller': 'controllers'}   # a built-in name, else a path
RUN = {'sim', 'plant', 'surface', 'params'}
PATHLIKE = re.compile(r'/|\.(ya?ml|csv|json|mcap|md|png|txt)$')


def _ignored_dirs():
    """Top folders .gitignore keeps out of the tree (bags/, out/, ...)."""
    out = set()
    for line in (ROOT / '.gitignore').read_text().splitlines():
        m = re.fullmatch(r'/?([\w.-]+)/\*?', line.strip())
        if m:
            out.add(m.group(1))
    return out


IGNORED = _ignored_dirs()


def code_blocks(path):
    """(language, first line number, text) of every fenced block of a page."""
    text = path.read_text()
    for m in FENCE.finditer(text):
        indent = len(m.group(1))
        body = '\n'.join(line[indent:] for line in m.group(3).splitlines())
        yield m.group(2), text.count('\n', 0, m.start()) + 2, body


def commands(path):
    """(line number, argv) of every command in the page's shell blocks."""
    for lang, first, body in code_blocks(path):
        if lang not in SHELL:
            continue
        logical, start = '', None
        for n, line in enumerate(body.splitlines(), first):
            start = n if start is None else start
            if line.rstrip().endswith('\\'):
                logical += line.rstrip()[:-1] + ' '
                continue
            logical += line
            argv = []
            for token in shlex.split(logical, comments=True) + [';']:
                if token in ('&&', '||', ';', '|'):
                    while argv and re.fullmatch(r'[A-Z_][A-Z0-9_]*=\S*', argv[0]):
                        argv.pop(0)   # VAR=value before a command
                    if argv:
                        yield start, argv
                    argv = []
                else:
                    argv.append(token)
            logical, start = '', None


def parse(argv):
    """The parser's namespace of `hfuzzy-nav argv`, None for --help; AssertionError
    with argparse's message if it does not parse."""
    err, out = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            return build_parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code == 0:
            return None
        raise AssertionError(err.getvalue().strip().splitlines()[-1]) from None


def builtin(kind, name):
    return (ROOT / 'config' / kind / f'{name}.yaml').is_file()


def in_tree(value):
    return (ROOT / value).exists() and Path(value).parts[0] not in IGNORED


def written_before(value, written):
    return any(value == w or value.startswith(w.rstrip('/') + '/') for w in written)


def hfuzzy_nav_problems(argv, written):
    """What is wrong with `hfuzzy-nav argv` on a page where `written` was written before."""
    try:
        args = parse(argv)
    except AssertionError as exc:
        return [str(exc)]
    if args is None:
        return []
    problems = []
    for dest, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        for v in (v for v in values if isinstance(v, str) and v in argv):
            if dest in WRITES:
                written.add(v)
            elif dest in READS:
                if dest in NAMED and not PATHLIKE.search(v):
                    if not builtin(NAMED[dest], v):
                        problems.append(f'{v}: no built-in {NAMED[dest][:-1]} of that name')
                elif not (in_tree(v) or written_before(v, written)):
                    problems.append(f'{v}: not in the tree, and no command before it on the '
                                    'page writes it')
    return problems


def script_problems(argv):
    script = ROOT / argv[0]
    if not (script.is_file() and os.access(script, os.X_OK)):
        return [f'{argv[0]}: no such executable script']
    if argv[0] == 'scripts/bench':
        try:
            parse(['bench', *argv[1:]])
        except AssertionError as exc:
            return [f'scripts/bench {" ".join(argv[1:])}: {exc}']
    missing = [a for a in argv[1:] if not a.startswith('-') and PATHLIKE.search(a)
               and not in_tree(a)]
    return [f'{a}: not in the tree' for a in missing]


def node(name):
    entry = {e.name: e for e in graph.NODES}.get(name.lstrip('/'))
    assert entry, f'{name}: no such node'
    return entry


def declared(entry):
    """Every parameter name a node declares."""
    from hfuzzy_nav.core.presets import PRESET_SCHEMA
    from hfuzzy_nav.core.robot import ROBOT_SCHEMA
    names = set(entry.schema.names()) | {'use_sim_time'}
    names |= set(ROBOT_SCHEMA.names()) if entry.robot_keys == ('*',) else set(entry.robot_keys)
    if entry.preset_sections:
        names |= {f.name for f in fields(graph.GraphArgs) if f.name.startswith('controller')}
        names |= {n for n in PRESET_SCHEMA.names()
                  if any(n == s or n.startswith(s + '.') for s in entry.preset_sections)}
    return names


def live_problems(argv):
    """What the tree can check of a command that needs a live stack."""
    problems = []
    try:
        if argv[:2] == ['ros2', 'run']:
            assert argv[2] == graph.PACKAGE, f'package {argv[2]}'
            entry = next((e for e in graph.NODES if e.executable == argv[3]), None)
            assert entry, f'{argv[3]}: no such executable'
            for flag, value in zip(argv, argv[1:]):
                if flag == '-p':
                    name = value.split(':=', 1)[0]
                    assert name in declared(entry), f'{entry.name} declares no {name}'
        elif argv[:2] == ['ros2', 'launch']:
            assert argv[2] == graph.PACKAGE, f'package {argv[2]}'
            launch = ROOT / 'launch' / argv[3]
            assert launch.is_file(), f'{argv[3]}: no such launch file'
            kind = re.search(r'graph\.(\w+Args)\b', launch.read_text()).group(1)
            arguments = {f.name for f in fields(getattr(graph, kind))}
            for a in argv[4:]:
                name = a.split(':=', 1)[0]
                assert name in arguments, f'{argv[3]} has no argument {name}'
        elif argv[:3] in (['ros2', 'param', 'set'], ['ros2', 'param', 'get']):
            assert argv[4] in declared(node(argv[3])), f'{argv[3]} declares no {argv[4]}'
        elif argv[:2] == ['ros2', 'lifecycle']:
            assert 'managed' in node(argv[3]).schema.names(), f'{argv[3]} is no lifecycle node'
        elif argv[:2] == ['colcon', 'build'] and '--packages-select' in argv:
            assert argv[argv.index('--packages-select') + 1] == graph.PACKAGE
    except AssertionError as exc:
        problems.append(str(exc))
    return problems


def normal(argv):
    return ' '.join(argv)


@pytest.mark.parametrize('page', PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_code_block_says_its_language(page):
    bare = [line for lang, line, _ in code_blocks(page) if not lang]
    assert not bare, f'{page.name}: blocks without a language at lines {bare}'


@pytest.mark.parametrize('page', PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_on_the_page_can_be_typed_as_shown(page):
    written, problems = set(), []
    for line, argv in commands(page):
        if argv[0] == 'hfuzzy-nav':
            found = hfuzzy_nav_problems(argv[1:], written)
        elif argv[0].startswith('scripts/'):
            found = script_problems(argv)
        elif normal(argv) in LIVE:
            found = live_problems(argv)
        else:
            found = ['neither hfuzzy-nav nor scripts/, and not in LIVE (commands that need a '
                     'live robot, stack or cluster)']
        problems += [f'{page.name}:{line}: {normal(argv)}: {p}' for p in found]
    assert not problems, '\n'.join(problems)


def test_the_pages_show_commands():
    shown = [argv[0] for page in PAGES for _, argv in commands(page)]
    assert shown.count('hfuzzy-nav') >= 20 and 'scripts/demo' in shown and 'scripts/test' in shown


def test_every_live_command_is_still_shown():
    shown = {normal(argv) for page in PAGES for _, argv in commands(page)}
    assert not LIVE - shown, f'in LIVE but on no page: {sorted(LIVE - shown)}'


def test_the_checks_have_teeth():
    written = set()
    assert hfuzzy_nav_problems(['sim', 's_curve', '--controler', 'paper'], written)
    assert hfuzzy_nav_problems(['sim', 'no_such_scenario'], written)
    assert hfuzzy_nav_problems(['analyze', 'bags/never_recorded'], written)
    assert not hfuzzy_nav_problems(['launch', 's_curve', '--record', 'bags/r1'], written)
    assert not hfuzzy_nav_problems(['analyze', 'bags/r1', '--plots', 'out/r1'], written)
    assert live_problems(['ros2', 'param', 'set', '/fuzzy_steering', 'no_such_key', '1'])
    assert live_problems(['ros2', 'launch', 'hfuzzy_nav', 'sim.launch.py', 'no_such_arg:=1'])
    assert live_problems(['ros2', 'run', 'hfuzzy_nav', 'no_such_node'])
    assert script_problems(['scripts/bench', 'no_such_bench'])


def cheap_commands():
    """The `hfuzzy-nav` commands of RUN's verbs the pages show whose inputs are all
    in the tree, once each: (argv with those inputs made absolute)."""
    out = {}
    for page in PAGES:
        for _, argv in commands(page):
            if argv[0] != 'hfuzzy-nav' or len(argv) < 2 or argv[1] not in RUN:
                continue
            if '--write' in argv or '--help' in argv:
                continue
            args = vars(parse(argv[1:]))
            reads = {v for d, v in args.items() if d in READS and isinstance(v, str) and v in argv}
            paths = {v for v in reads if PATHLIKE.search(v)}
            if all(in_tree(v) for v in paths):
                out[normal(argv)] = [str(ROOT / a) if a in paths else a for a in argv[1:]]
    return out


CHEAP = cheap_commands()


@pytest.mark.parametrize('argv', list(CHEAP.values()), ids=list(CHEAP))
def test_the_cheap_commands_run(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)   # what they write lands here
    assert main(argv) in (0, None), capsys.readouterr()
    assert capsys.readouterr().out.strip()


def test_the_cheap_commands_cover_every_runnable_verb():
    assert {argv[0] for argv in CHEAP.values()} == RUN


def verbs():
    sub = build_parser()._subparsers._group_actions[0]
    out = []
    for name, parser in sub.choices.items():
        out.append([name])
        nested = [a for a in parser._actions if a.__class__.__name__ == '_SubParsersAction']
        out += [[name, inner] for a in nested for inner in a.choices]
    return out


@pytest.mark.parametrize('argv', verbs(), ids=' '.join)
def test_every_verb_answers_help(argv, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*argv, '--help'])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f'usage: hfuzzy-nav {" ".join(argv)}')
