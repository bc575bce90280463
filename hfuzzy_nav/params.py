"""Node parameter schemas: one declaration per parameter (type, default,
description, range), checked without ROS so that bad values are refused
with a message naming the key, both at start-up and on live updates."""
import math
from dataclasses import dataclass

from .config import flatten

_TYPES = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: object
    description: str
    low: float = None           # inclusive bounds for numbers
    high: float = None
    choices: tuple = None       # allowed strings
    read_only: bool = False

    @property
    def kind(self):
        if isinstance(self.default, list):
            return 'string_array' if self.default and isinstance(self.default[0], str) else 'double_array'
        return _TYPES[type(self.default)]

    def check(self, value):
        """`value` coerced to the spec's type, or ValueError naming the parameter."""
        kind = self.kind
        name = self.name
        if kind == 'double':
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'parameter {name}: expected a number, got {value!r}')
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f'parameter {name}: must be finite, got {value}')
        elif kind == 'integer':
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f'parameter {name}: expected an integer, got {value!r}')
        elif kind == 'bool':
            if not isinstance(value, bool):
                raise ValueError(f'parameter {name}: expected true or false, got {value!r}')
        elif kind == 'string':
            if not isinstance(value, str):
                raise ValueError(f'parameter {name}: expected a string, got {value!r}')
        elif kind == 'double_array':
            try:
                value = [float(v) for v in value]
            except (TypeError, ValueError):
                raise ValueError(f'parameter {name}: expected a list of numbers, got {value!r}') from None
            if not all(math.isfinite(v) for v in value):
                raise ValueError(f'parameter {name}: values must be finite, got {value}')
        elif kind == 'string_array':
            value = [str(v) for v in value]
        if kind in ('double', 'integer'):
            if self.low is not None and value < self.low:
                raise ValueError(f'parameter {name}: must be >= {self.low}, got {value}')
            if self.high is not None and value > self.high:
                raise ValueError(f'parameter {name}: must be <= {self.high}, got {value}')
        if self.choices and value not in self.choices:
            raise ValueError(f'parameter {name}: must be one of {", ".join(self.choices)}, got {value!r}')
        return value


def specs_from_tree(tree, prefix, describe, read_only=False):
    """ParamSpecs for every leaf of a nested mapping (a preset, the robot):
    names are dotted paths under `prefix`; `describe(path)` gives the text.
    Scalars keep their YAML type (write 1.0 for a double); number lists
    become double arrays."""
    specs = []
    for path, value in flatten(tree).items():
        if isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value):
            value = [float(v) for v in value]
        if isinstance(value, list) and not value:
            continue
        if isinstance(value, list) and any(isinstance(v, (list, dict)) for v in value):
            continue  # nested lists have no ROS parameter type
        specs.append(ParamSpec(f'{prefix}{path}', value, describe(path), read_only=read_only))
    return specs
