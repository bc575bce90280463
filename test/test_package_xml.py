"""package.xml declares what the code imports, and nothing it does not.

Every Python file of the package (hfuzzy_nav/, sim_plant/, launch/, the Python
files in scripts/) is parsed with `ast`; each top-level module it imports,
apart from the standard library and the project's own packages, must be a
dependency: a ROS package by its own name, a Python library by its rosdep key
(both as <exec_depend> or <depend>), or, for a library rosdep has no key for, a
line of requirements.txt and a mention in a package.xml comment saying it
comes from pip. The files under test/ are checked the same way against
<test_depend> (plus what the runtime already declares) and
requirements-test.txt (plus requirements.txt, which the venv also installs).
In reverse, every <exec_depend> and <test_depend> must be imported somewhere,
or be listed, with its reason, in UNIMPORTED_DEPENDS below. The file is also
checked to be a valid format 3 manifest that agrees with setup.py.
"""
import ast
import re
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_XML = ROOT / 'package.xml'
RUNTIME_DIRS = ('hfuzzy_nav', 'sim_plant', 'launch', 'scripts')
TEST_DIRS = ('test',)
OWN_PACKAGES = {'hfuzzy_nav', 'sim_plant'}

# Imported module -> package.xml dependency key.
# ROS packages: the module is the package.
ROS_PACKAGES = {
    'rclpy', 'rcl_interfaces', 'ament_index_python', 'launch', 'launch_ros',
    'builtin_interfaces', 'geometry_msgs', 'nav_msgs', 'sensor_msgs', 'std_msgs',
    'rosgraph_msgs', 'diagnostic_msgs', 'lifecycle_msgs', 'action_msgs', 'tf2_msgs',
    'nav2_msgs', 'unique_identifier_msgs', 'visualization_msgs', 'tf2_ros', 'service_msgs',
}
# Python libraries with a rosdep key (rosdistro's rosdep/python.yaml).
ROSDEP_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'numba': 'python3-numba',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'pytest': 'python3-pytest',
}
# Python libraries without a rosdep key: module -> the pip distribution that
# must be in requirements.txt (runtime) or requirements-test.txt (tests).
PIP_ONLY = {
    'mcap': 'mcap',
    'mcap_ros2': 'mcap-ros2-support',
    'rosbags': 'rosbags',
    'fuzzylite': 'pyfuzzylite',
    'simpful': 'simpful',
    'colcon_core': 'colcon-core',
    'colcon_ros': 'colcon-ros',
    'optuna': 'optuna',
    'distributed': 'dask',   # requirements.txt's dask[distributed] installs it
}
# A submodule import that also needs another package of its own: nodes built
# on rclpy.lifecycle serve the lifecycle_msgs services and topics.
IMPLIED = {
    'rclpy.lifecycle': ('lifecycle_msgs',),
}
# Runtime imports that requirements-test.txt may satisfy instead of
# requirements.txt: optional, the code catches the ImportError.
OPTIONAL_RUNTIME = {
    # the compute benchmark compares the fuzzy engine with simpful when it is installed
    'simpful': 'hfuzzy_nav/studies/bench.py',
}
# Dependencies nothing imports, each with why it is declared anyway. An entry
# that becomes imported fails test_the_allowances_are_still_needed: remove it.
UNIMPORTED_DEPENDS = {}

# REP 149 (format 3): the elements a <package> may contain.
FORMAT3_ELEMENTS = {
    'name', 'version', 'description', 'maintainer', 'license', 'url', 'author',
    'build_depend', 'build_export_depend', 'buildtool_depend', 'buildtool_export_depend',
    'exec_depend', 'depend', 'doc_depend', 'test_depend', 'conflict', 'replace',
    'group_depend', 'member_of_group', 'export',
}
DEPEND_TAGS = {t for t in FORMAT3_ELEMENTS if t.endswith('_depend')} | {'depend'}
TYPE_STRING = re.compile(r'([a-z][a-z0-9_]*)/(?:msg|srv|action)/[A-Z][A-Za-z0-9]*')


# ---------------------------------------------------------------- reading

def python_files(dirs):
    for d in dirs:
        for path in sorted((ROOT / d).rglob('*')):
            if not path.is_file() or '__pycache__' in path.parts:
                continue
            if path.suffix == '.py':
                yield path
            elif not path.suffix:
                with open(path, 'rb') as f:
                    first = f.readline()
                if first.startswith(b'#!') and b'python' in first:
                    yield path


def imports_of(path):
    """(dotted names imported, ROS packages named by full type strings) of a file."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    names, type_packages = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level or not node.module:
                continue  # relative: the project's own
            names.add(node.module)
            names.update(f'{node.module}.{alias.name}' for alias in node.names if alias.name != '*')
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant) \
                and isinstance(node.args[0].value, str):
            func = node.func
            called = func.id if isinstance(func, ast.Name) else \
                func.attr if isinstance(func, ast.Attribute) else None
            if called in ('__import__', 'import_module') and not node.args[0].value.startswith('.'):
                names.add(node.args[0].value)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            m = TYPE_STRING.fullmatch(node.value)
            if m:
                type_packages.add(m.group(1))
    return names, type_packages


def local_test_modules():
    """Modules that live in test/ itself (ros_harness, fuzzy_oracle, conftest...)."""
    out = set()
    for d in TEST_DIRS:
        for p in (ROOT / d).iterdir():
            if p.suffix == '.py':
                out.add(p.stem)
            elif p.is_dir() and (p / '__init__.py').exists():
                out.add(p.name)
    return out


def collect(dirs, skip=(), type_strings=False):
    """{top-level module or implied package: {file, ...}}; type strings count
    as uses of their package only when `type_strings` (runtime code, where
    they are resolved to classes; in the tests they are bag data)."""
    used = defaultdict(set)
    for path in python_files(dirs):
        rel = str(path.relative_to(ROOT))
        names, type_packages = imports_of(path)
        for name in names:
            top = name.split('.')[0]
            if top in sys.stdlib_module_names or top in OWN_PACKAGES or top in skip:
                continue
            used[top].add(rel)
            for prefix, packages in IMPLIED.items():
                if name == prefix or name.startswith(prefix + '.'):
                    for pkg in packages:
                        used[pkg].add(f'{rel} ({prefix})')
        if type_strings:
            for pkg in type_packages:
                used[pkg].add(f'{rel} (type string)')
    return used


def canonical(dist):
    return re.sub(r'[-_.]+', '-', dist).lower()


def requirements(name):
    out = set()
    for line in (ROOT / name).read_text(encoding='utf-8').splitlines():
        line = line.split('#', 1)[0].strip()
        if not line or line.startswith('-'):
            continue
        m = re.match(r'[A-Za-z0-9][A-Za-z0-9._-]*', line)
        if m:
            out.add(canonical(m.group(0)))
    return out


def manifest():
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    return ET.parse(PACKAGE_XML, parser).getroot()


def elements(root):
    return [e for e in root if isinstance(e.tag, str)]


def comments(root):
    return [e.text or '' for e in root.iter() if e.tag is ET.Comment]


def depends(root, *tags):
    return {(e.text or '').strip() for e in elements(root) if e.tag in tags}


def named_as_pip(dist, root):
    pattern = re.compile(r'(?<![\w-])' + re.escape(dist) + r'(?![\w-])', re.IGNORECASE)
    return any('pip' in c.lower() and pattern.search(c) for c in comments(root))


def setup_keywords():
    tree = ast.parse((ROOT / 'setup.py').read_text(encoding='utf-8'))
    constants = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    constants[target.id] = node.value.value
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            out = {}
            for kw in node.keywords:
                if isinstance(kw.value, ast.Constant):
                    out[kw.arg] = kw.value.value
                elif isinstance(kw.value, ast.Name) and kw.value.id in constants:
                    out[kw.arg] = constants[kw.value.id]
            return out
    raise AssertionError('setup.py has no setup(...) call')


# ---------------------------------------------------------------- checking

def check(used, deps, pip_files, what, dep_tag):
    """Problems of `used` against the declared `deps` and `pip_files`."""
    root = manifest()
    pip = {f: requirements(f) for f in pip_files}
    problems = []
    for module, files in sorted(used.items()):
        files = sorted(files)
        where = ', '.join(files[:3]) + (f' and {len(files) - 3} more' if len(files) > 3 else '')
        if module in ROS_PACKAGES or module in ROSDEP_KEYS:
            key = ROSDEP_KEYS.get(module, module)
            if key not in deps:
                problems.append(f'{where} imports {module}: add <{dep_tag}>{key}</{dep_tag}> '
                                f'to package.xml' + (' (or <exec_depend> if the package needs it too)'
                                                     if dep_tag == 'test_depend' else ''))
        elif module in PIP_ONLY:
            dist = PIP_ONLY[module]
            files_ok = [f for f in pip_files if canonical(dist) in pip[f]]
            if not files_ok:
                problems.append(f'{where} imports {module}, which has no rosdep key: add {dist} to '
                                f'{" or ".join(pip_files)}')
            if not named_as_pip(dist, root):
                problems.append(f'{where} imports {module}: name {dist} in a package.xml comment '
                                f'saying it comes from pip ({pip_files[0]})')
        else:
            problems.append(
                f'{where} imports {module}, which test/test_package_xml.py does not know ({what}): '
                f'if it is a ROS package, add it to ROS_PACKAGES and <{dep_tag}>{module}</{dep_tag}> '
                f'to package.xml; if it is a Python library with a rosdep key (rosdep resolve, '
                f'rosdistro rosdep/python.yaml), add module -> key to ROSDEP_KEYS and '
                f'<{dep_tag}>key</{dep_tag}> to package.xml; if it has none, add module -> pip '
                f'distribution to PIP_ONLY, the distribution to {pip_files[0]} and to the pip '
                f'comment of package.xml')
    return problems


def runtime_used():
    return collect(RUNTIME_DIRS, type_strings=True)


def used_by_tests():
    return collect(TEST_DIRS, skip=local_test_modules())


def run_deps(root):
    return depends(root, 'exec_depend', 'depend')


def test_package_xml_declares_every_runtime_import():
    used = runtime_used()
    assert 'rclpy' in used and 'numpy' in used, 'the import scan found nothing: is ROOT right?'
    optional = {m: f for m, f in used.items() if m in OPTIONAL_RUNTIME}
    required = {m: f for m, f in used.items() if m not in OPTIONAL_RUNTIME}
    root = manifest()
    problems = check(required, run_deps(root), ['requirements.txt'], 'runtime code', 'exec_depend')
    problems += check(optional, run_deps(root), ['requirements-test.txt', 'requirements.txt'],
                      'optional runtime import', 'exec_depend')
    assert not problems, '\n'.join(problems)


def test_package_xml_declares_every_test_import():
    used = used_by_tests()
    assert 'pytest' in used, 'the import scan of test/ found nothing: is ROOT right?'
    root = manifest()
    deps = depends(root, 'test_depend') | run_deps(root)
    problems = check(used, deps, ['requirements-test.txt', 'requirements.txt'], 'tests', 'test_depend')
    assert not problems, '\n'.join(problems)


def _keys(used):
    return {ROSDEP_KEYS.get(m, m) for m in used}


def test_every_dependency_is_imported_somewhere():
    root = manifest()
    runtime = _keys(runtime_used())
    unused_exec = sorted(run_deps(root) - runtime - set(UNIMPORTED_DEPENDS))
    assert not unused_exec, (
        f'package.xml declares {unused_exec} as exec_depend/depend but no runtime code imports '
        f'them: remove them, move test-only ones to <test_depend>, or list them with the reason '
        f'in UNIMPORTED_DEPENDS of test/test_package_xml.py')
    unused_test = sorted(depends(root, 'test_depend') - _keys(used_by_tests()) - set(UNIMPORTED_DEPENDS))
    assert not unused_test, f'package.xml declares test_depend {unused_test} that nothing imports'


def test_the_allowances_are_still_needed():
    """An allowance for an unimported dependency goes once the import exists."""
    root = manifest()
    declared = depends(root, *DEPEND_TAGS)
    used = _keys(runtime_used()) | _keys(used_by_tests())
    stale = sorted(d for d in UNIMPORTED_DEPENDS if d in used)
    assert not stale, (f'{stale} are imported now: remove them from UNIMPORTED_DEPENDS in '
                       f'test/test_package_xml.py')
    undeclared = sorted(d for d in UNIMPORTED_DEPENDS if d not in declared)
    assert not undeclared, f'UNIMPORTED_DEPENDS lists {undeclared}, which package.xml does not declare'
    runtime = runtime_used()
    gone = sorted(m for m in OPTIONAL_RUNTIME if m not in runtime)
    assert not gone, f'{gone} are no longer imported by runtime code: remove them from OPTIONAL_RUNTIME'


def test_package_xml_is_a_valid_format_3_manifest():
    root = manifest()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    tags = [e.tag for e in elements(root)]
    unknown = sorted(set(tags) - FORMAT3_ELEMENTS)
    assert not unknown, f'not format 3 elements: {unknown}'
    for tag in ('name', 'version', 'description'):
        assert tags.count(tag) == 1, f'package.xml needs exactly one <{tag}>'
    setup = setup_keywords()
    assert root.findtext('name') == 'hfuzzy_nav' == setup.get('name')
    version = root.findtext('version')
    assert re.fullmatch(r'\d+\.\d+\.\d+', version), f'version {version!r} is not X.Y.Z (REP 149)'
    assert version == setup.get('version'), f'package.xml {version} != setup.py {setup.get("version")}'
    assert (root.findtext('description') or '').strip()
    maintainers = root.findall('maintainer')
    assert maintainers and all(m.get('email') and (m.text or '').strip() for m in maintainers)
    licenses = [(e.text or '').strip() for e in root.findall('license')]
    assert licenses == ['Apache-2.0'] and setup.get('license') == 'Apache-2.0'
    assert root.findtext('export/build_type') == 'ament_python'
    seen = defaultdict(list)
    for e in elements(root):
        if e.tag in DEPEND_TAGS:
            seen[(e.tag, (e.text or '').strip())].append(e)
    assert not [k for k, v in seen.items() if len(v) > 1], 'a dependency is declared twice'
    assert all(name for _, name in seen), 'an empty dependency element'


def test_the_license_file_is_the_apache_license_2_0():
    text = (ROOT / 'LICENSE').read_text(encoding='utf-8')
    words = ' '.join(text.split())
    assert words.startswith('Apache License Version 2.0, January 2004 http://www.apache.org/licenses/')
    assert 'END OF TERMS AND CONDITIONS' in words
