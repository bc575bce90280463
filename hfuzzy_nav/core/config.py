"""Loading YAML configuration: where config lives, merging presets,
command-line overrides, and typed look-ups that name the bad key."""
import copy
import os
import re
from pathlib import Path

import yaml

from hfuzzy_nav.core.errors import ConfigError
from hfuzzy_nav.core.schema import Param

PACKAGE = 'hfuzzy_nav'
MAX_FILE_BYTES = 1024 * 1024   # config, scenario and rule files are a few kB


class BoundedLoader(yaml.SafeLoader):
    """safe_load without aliases (a few lines of them can expand to gigabytes,
    and no config file here needs one), and with `1e9` read as the number it
    looks like (YAML 1.1 wants `1.0e+9`)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.YAMLError(f'aliases are not allowed (line {event.start_mark.line + 1})')
        return super().compose_node(parent, index)


BoundedLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float', re.compile(r'^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$'),
    list('-+0123456789'))


def parse_yaml(text):
    """yaml.safe_load with BoundedLoader: the one way this package reads YAML."""
    try:
        return yaml.load(text, Loader=BoundedLoader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise yaml.YAMLError('nested too deeply') from None


def config_dir():
    """The package's config directory: $HFUZZY_NAV_CONFIG_DIR, the source
    tree's `config/`, or the installed share directory (colcon)."""
    env = os.environ.get('HFUZZY_NAV_CONFIG_DIR')
    if env:
        return Path(env)
    source_tree = Path(__file__).resolve().parents[2] / 'config'
    if source_tree.is_dir():
        return source_tree
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE)) / 'config'
    except Exception:  # noqa: BLE001 - any failure means "not installed with ament"
        return source_tree


def load_yaml(path):
    """A YAML mapping from `path`, or a ConfigError saying why not."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(path, 'file', f'{size} bytes: larger than {MAX_FILE_BYTES} bytes')
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(path, 'file', 'not found') from None
    except UnicodeDecodeError:
        raise ConfigError(path, 'file', 'not text (not UTF-8)') from None
    except OSError as exc:
        raise ConfigError(path, 'file', f'cannot be read: {exc.strerror}') from None
    try:
        data = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark else ''
        problem = getattr(exc, 'problem', None) or str(exc) or 'invalid YAML'
        raise ConfigError(path, 'file', f'malformed YAML{where}: {problem}') from None
    if not isinstance(data, dict):
        raise ConfigError(path, 'file', 'must hold a YAML mapping at top level')
    return data


def deep_merge(base, override):
    """A copy of `base` with `override`'s keys merged in, recursively."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse_assignment(text):
    """`a.b.c=VALUE` -> (['a', 'b', 'c'], value parsed as a YAML scalar)."""
    if '=' not in text:
        raise ConfigError('--set', text, 'expected KEY=VALUE')
    key, raw = text.split('=', 1)
    key = key.strip()
    if not key or any(not part for part in key.split('.')):
        raise ConfigError('--set', text, 'empty key')
    try:
        value = parse_yaml(raw) if raw.strip() else ''
    except yaml.YAMLError:
        raise ConfigError('--set', key, f'value {raw!r} is not valid YAML') from None
    return key.split('.'), value


def set_dotted(tree, parts, value, source='--set'):
    """Set tree[parts[0]][parts[1]]... = value; the key must already exist."""
    node = tree
    for depth, part in enumerate(parts[:-1]):
        if not isinstance(node, dict) or part not in node or not isinstance(node[part], dict):
            raise ConfigError(source, '.'.join(parts), f'unknown key {".".join(parts[:depth + 1])!r}')
        node = node[part]
    if parts[-1] not in node:
        known = ', '.join(sorted(node))
        raise ConfigError(source, '.'.join(parts), f'unknown key; known here: {known}')
    node[parts[-1]] = value


class Section:
    """Typed, validated access to one mapping of a config file.

    Every getter names `source` and the dotted key in its error, so a bad
    value is found at once.
    """

    def __init__(self, data, source, prefix=''):
        if not isinstance(data, dict):
            raise ConfigError(source, prefix.rstrip('.') or 'file', 'must be a mapping')
        self.data, self.source, self.prefix = data, source, prefix

    def key(self, name):
        return f'{self.prefix}{name}'

    def section(self, name):
        if name not in self.data:
            raise ConfigError(self.source, self.key(name), 'missing section')
        return Section(self.data[name], self.source, f'{self.prefix}{name}.')

    def optional_section(self, name):
        return Section(self.data.get(name) or {}, self.source, f'{self.prefix}{name}.')

    def raw(self, name, default=...):
        if name not in self.data:
            if default is ...:
                raise ConfigError(self.source, self.key(name), 'missing')
            return default
        return self.data[name]

    def _check(self, name, default, kind, **limits):
        return Param(self.key(name), kind, '', '', **limits).check(self.raw(name, default), self.source)

    def number(self, name, default=..., low=None, high=None, low_open=False):
        return self._check(name, default, 'double', low=low, high=high, low_open=low_open)

    def positive(self, name, default=...):
        return self.number(name, default, low=0.0, low_open=True)

    def choice(self, name, choices, default=...):
        return self._check(name, default, 'string', choices=tuple(choices))

    def check_known(self, known):
        """Reject keys that are not in `known` (typos must not pass silently)."""
        extra = sorted(set(self.data) - set(known))
        if extra:
            raise ConfigError(self.source, self.key(extra[0]),
                              f'unknown key; known here: {", ".join(sorted(known))}')


def finite_number(source, key, value):
    """`value` as a finite float, or a ConfigError naming `key`."""
    return Param(key, 'double', '', '').check(value, source)
