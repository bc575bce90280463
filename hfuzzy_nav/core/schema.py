"""One declaration per parameter: name, type, unit, default, range or
choices, description. From it come the checks of YAML files (one-line
errors naming the file and the key), the ROS parameter descriptors, the
checks on live retunes, and the README's parameter tables.

A name may hold placeholders in braces for a family of keys whose names
come from a file (`steering.inputs.{input}.terms.{term}`: the terms a
preset defines); `{input}` matches one dotted part.

A number may also carry `tune`, the (low, high) range `hfuzzy-nav tune`
searches (inside the parameter's own range; `tune_log` samples it on a log
scale, for gains that may span decades): the schema marks what is tunable.
"""
import difflib
import math
import re
from dataclasses import dataclass

from hfuzzy_nav.core.errors import ConfigError

KINDS = ('double', 'integer', 'bool', 'string', 'double_array', 'string_array')
FROM_FILE = None  # default of a parameter whose value a file gives (robot.yaml, a preset)


@dataclass(frozen=True)
class Param:
    name: str
    kind: str
    unit: str
    description: str
    default: object = FROM_FILE
    low: float = None            # inclusive, unless low_open
    high: float = None           # inclusive
    low_open: bool = False
    choices: tuple = None
    length: int = None           # arrays of a fixed length
    read_only: bool = False      # set at start-up only
    tune: tuple = None           # (low, high): the range `hfuzzy-nav tune` searches
    tune_log: bool = False       # search `tune` on a log scale (low > 0)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f'{self.name}: unknown kind {self.kind!r}')
        if self.default is not FROM_FILE:
            self.check(self.default, 'schema')
        if self.tune is not None:
            self._check_tune()
        elif self.tune_log:
            raise ValueError(f'{self.name}: tune_log without a tune range')

    @property
    def tunable(self):
        return self.tune is not None

    def _check_tune(self):
        """A tune range is a schema bug unless it is (low, high), low < high, inside
        the parameter's own range, of a number that is not start-up only."""
        if self.kind not in ('double', 'integer') or self.read_only:
            raise ValueError(f'{self.name}: only live numbers can be tuned')
        if not (isinstance(self.tune, tuple) and len(self.tune) == 2):
            raise ValueError(f'{self.name}: tune must be (low, high), got {self.tune!r}')
        lo, hi = self.tune
        if not lo < hi:
            raise ValueError(f'{self.name}: tune low {lo} must be below high {hi}')
        for bound in (lo, hi):
            try:
                self.check(bound, 'schema')
            except ConfigError as exc:
                raise ValueError(f'{self.name}: tune range {self.tune} leaves the parameter\'s '
                                 f'range {self.range_text()}: {exc}') from None
        if self.tune_log and lo <= 0:
            raise ValueError(f'{self.name}: a log tune range needs low > 0, got {lo}')

    def tune_text(self):
        """The tune range as text, or '' for a parameter that is not tuned."""
        if self.tune is None:
            return ''
        return f'[{_fmt(self.tune[0])}, {_fmt(self.tune[1])}]' + (' log' if self.tune_log else '')

    @property
    def is_family(self):
        return '{' in self.name

    def matches(self, key):
        return name_matches(self.name, key)

    def range_text(self):
        """The range or choices as the README shows them."""
        if self.choices:
            return ', '.join(self.choices)
        if self.low is None and self.high is None:
            return f'{self.length} values' if self.length else ''
        low = '' if self.low is None else (f'> {_fmt(self.low)}' if self.low_open else f'>= {_fmt(self.low)}')
        high = '' if self.high is None else f'<= {_fmt(self.high)}'
        if low and high:
            return (f'({_fmt(self.low)}, {_fmt(self.high)}]' if self.low_open
                    else f'[{_fmt(self.low)}, {_fmt(self.high)}]')
        return low or high

    def check(self, value, source='parameter', key=None):
        """`value` coerced to the declared kind, or a ConfigError naming the key."""
        key = key or self.name
        kind = self.kind
        if kind in ('double', 'integer'):
            value = _number(value, kind == 'integer', source, key)
            self._check_range(value, source, key)
        elif kind == 'bool':
            if not isinstance(value, bool):
                raise ConfigError(source, key, f'expected true or false, got {value!r}')
        elif kind == 'string':
            if not isinstance(value, str):
                raise ConfigError(source, key, f'expected a string, got {value!r}')
        else:
            if isinstance(value, (str, bytes, dict)) or not hasattr(value, '__len__'):
                raise ConfigError(source, key, f'expected a list, got {value!r}')
            if self.length is not None and len(value) != self.length:
                raise ConfigError(source, key, f'expected {self.length} values, got {len(value)}')
            if kind == 'double_array':   # rclpy gives array('d'): any sequence will do
                value = [_number(v, False, source, key) for v in value]
                for v in value:
                    self._check_range(v, source, key)
            else:
                if not all(isinstance(v, str) for v in value):
                    raise ConfigError(source, key, f'expected a list of names, got {value!r}')
                value = list(value)
        if self.choices and value not in self.choices:
            raise ConfigError(source, key,
                              f'must be one of {", ".join(self.choices)}, got {value!r}')
        return value

    def _check_range(self, value, source, key):
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            op = '>' if self.low_open else '>='
            raise ConfigError(source, key, f'must be {op} {_fmt(self.low)}, got {value}')
        if self.high is not None and value > self.high:
            raise ConfigError(source, key, f'must be <= {_fmt(self.high)}, got {value}')


def _fmt(x):
    return str(x) if isinstance(x, int) else f'{x:g}'


def _number(value, integer, source, key):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        what = 'an integer' if integer else 'a number'
        raise ConfigError(source, key, f'expected {what}, got {value!r}')
    if integer:
        if isinstance(value, float):
            raise ConfigError(source, key, f'expected an integer, got {value!r}')
        return value
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(source, key, f'expected a finite number, got {value}')
    return value


_PATTERNS = {}


def name_matches(name, key):
    """Whether `key` is `name`, or one of the family `name` describes."""
    return name == key or ('{' in name and bool(_pattern(name).fullmatch(key)))


def nearest(key, names):
    """'; did you mean X?' for the closest of `names` to a misspelt `key`, or ''."""
    close = difflib.get_close_matches(key, sorted(n for n in names if '{' not in n), n=1, cutoff=0.6)
    return f'; did you mean {close[0]}?' if close else ''


def _pattern(name):
    if name not in _PATTERNS:
        parts = re.split(r'(\{[^}]+\})', name)
        _PATTERNS[name] = re.compile(''.join(r'[^.]+' if p.startswith('{') else re.escape(p)
                                             for p in parts))
    return _PATTERNS[name]


def flatten(tree, prefix=''):
    """{'a': {'b': 1}} -> {'a.b': 1}."""
    out = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def unflatten(flat):
    """{'a.b': 1} -> {'a': {'b': 1}}."""
    out = {}
    for name, value in flat.items():
        node = out
        parts = name.split('.')
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


class Schema:
    """The parameters of one kind of file or node, in declaration order."""

    def __init__(self, title, params):
        self.title = title
        self.params = tuple(params)
        self.by_name = {p.name: p for p in self.params if not p.is_family}
        self.families = tuple(p for p in self.params if p.is_family)
        if len(self.by_name) + len(self.families) != len(self.params):
            raise ValueError(f'{title}: a parameter is declared twice')

    def __iter__(self):
        return iter(self.params)

    def find(self, key):
        """The Param that declares `key`, or None."""
        param = self.by_name.get(key)
        if param is None:
            param = next((f for f in self.families if f.matches(key)), None)
        return param

    def names(self):
        return [p.name for p in self.params]

    def unknown(self, source, key):
        """The ConfigError for a key nothing declares, with the nearest valid name."""
        return ConfigError(source, key, f'unknown key{nearest(key, self.names())}')

    def check_flat(self, flat, source):
        """Every key of a flat {dotted key: value} checked: {key: coerced value}."""
        out = {}
        for key, value in flat.items():
            param = self.find(key)
            if param is None:
                raise self.unknown(source, key)
            out[key] = param.check(value, source, key)
        return out

    def check_tree(self, tree, source, ignore=()):
        """A nested mapping (a YAML file) checked key by key; returns the flat values.
        Top-level keys in `ignore` (metadata such as `description`) are skipped."""
        if not isinstance(tree, dict):
            raise ConfigError(source, 'file', 'must hold a YAML mapping')
        flat = flatten({k: v for k, v in tree.items() if k not in ignore})
        return self.check_flat(flat, source)

    def defaults(self):
        """{name: default} of the parameters that have one in the schema."""
        return {p.name: p.default for p in self.params if p.default is not FROM_FILE}
