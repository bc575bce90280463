"""A controller preset exposed as ROS parameters: `controller`
selects the file, and each of its keys under the node's sections
(steering.lookahead_m, ...) is a parameter of its own, declared from
PRESET_SCHEMA with the preset's value as default, so a params file or a
live update can retune any gain or term. A retune is checked and applied
without reading any file; only the parts it touches are rebuilt."""
from hfuzzy_nav.core.errors import ConfigError, HfuzzyError
from hfuzzy_nav.core.presets import PRESET_SCHEMA, ControllerPreset, load_preset_dict, preset_path
from hfuzzy_nav.core.schema import flatten
from hfuzzy_nav.ros.common import StartupError
from hfuzzy_nav.ros.graph import CONTROLLER
from hfuzzy_nav.ros.parameters import check_updates, declare

SOURCE = f'parameter {CONTROLLER.name}'


class PresetParameters:
    """Declares `controller` and the preset's keys under `sections` on
    `node`; keeps the ControllerPreset they describe."""

    def __init__(self, node, sections):
        name = declare(node, [CONTROLLER])[CONTROLLER.name]
        try:
            path = preset_path(name, SOURCE)
            data = load_preset_dict(path)
            preset = ControllerPreset(data, path)
        except HfuzzyError as exc:
            named = isinstance(exc, ConfigError) and exc.source == SOURCE
            raise StartupError(str(exc) if named else f'{SOURCE}: {exc}') from None
        flat = dict(PRESET_SCHEMA.defaults(), **flatten(data))
        mine = {k: v for k, v in flat.items()
                if any(k == s or k.startswith(s + '.') for s in sections)}
        keys = {k: PRESET_SCHEMA.find(k) for k in mine}
        values = declare(node, [(p, k) for k, p in keys.items()], mine)
        self.params = dict(keys, **{CONTROLLER.name: CONTROLLER})
        changed = {k: v for k, v in values.items() if v != mine[k]}
        try:
            self.preset = preset.with_updates(changed) if changed else preset
        except HfuzzyError as exc:
            raise StartupError(str(exc)) from None

    def check_parameters(self, node_params, params):
        """(updates, new preset or None, None) or (None, None, reason) for a
        set-parameters request touching the node's own or the preset's keys."""
        updates, reason = check_updates(dict(node_params, **self.params), params)
        if updates is None:
            return None, None, reason
        relevant = {k: v for k, v in updates.items() if k in self.params}
        if not relevant:
            return updates, None, None
        try:
            preset = self.preset.with_updates(relevant)
        except HfuzzyError as exc:
            return None, None, str(exc)
        self.preset = preset
        return updates, preset, None
