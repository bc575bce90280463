"""A controller preset exposed as ROS parameters: `controller_preset`
selects the file, and each of its keys (steering.lookahead_m, ...) is a
parameter of its own, declared with the preset's value as default, so a
parameter file or a live update can retune any gain or term."""
import copy

from ..config import set_dotted
from ..controller import ControllerPreset, load_preset_dict, preset_path
from ..errors import HfuzzyError
from ..params import ParamSpec, specs_from_tree
from .common import StartupError, check_updates, declare

PRESET_SPEC = ParamSpec('controller_preset', 'paper',
                        'controller preset: paper, enhanced or a path to a preset .yaml',
                        read_only=True)


def _describe(path):
    parts = path.split('.')
    if 'terms' in parts and parts[-2] == 'terms':
        return f'[left_foot, vertex, right_foot] of term {parts[-1]} of input {parts[-3]}'
    return f'controller preset key {path} (see config/controllers/paper.yaml)'


class PresetParams:
    """Declares the preset's parameters under `sections` on `node` and keeps
    the validated ControllerPreset they describe."""

    def __init__(self, node, sections):
        name = declare(node, [PRESET_SPEC])['controller_preset']
        try:
            self.path = preset_path(name)
            self.data = load_preset_dict(self.path)
        except HfuzzyError as exc:
            raise StartupError(f'parameter controller_preset: {exc}') from None
        subtree = {k: v for k, v in self.data.items() if k in sections}
        self.specs = specs_from_tree(subtree, '', _describe)
        values = declare(node, self.specs)
        self.data = self._apply(self.data, values)
        try:
            self.preset = ControllerPreset(self.data, self.path)
        except HfuzzyError as exc:
            raise StartupError(str(exc)) from None
        self.by_name = {s.name: s for s in self.specs}

    def _apply(self, data, values):
        data = copy.deepcopy(data)
        for name, value in values.items():
            set_dotted(data, name.split('.'), value, source='parameter')
        return data

    def check_parameters(self, node_specs, params):
        """(updates, new preset or None, None) or (None, None, reason) for a
        set-parameters request touching the node's own or the preset's keys."""
        updates, reason = check_updates(node_specs, params)
        if updates is None:
            return None, None, reason
        preset, reason = self.try_update(updates)
        if reason:
            return None, None, reason
        return updates, preset, None

    def try_update(self, updates):
        """(new ControllerPreset, None) or (None, reason) for validated updates."""
        relevant = {k: v for k, v in updates.items() if k in self.by_name}
        if not relevant:
            return None, None
        candidate = self._apply(self.data, relevant)
        try:
            preset = ControllerPreset(candidate, self.path)
        except HfuzzyError as exc:
            return None, str(exc)
        self.data, self.preset = candidate, preset
        return preset, None

