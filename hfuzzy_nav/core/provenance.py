"""What a recorded run was made of: the controller, the scenario and the
plant's robot, as the launchers hand them to the recorder and the bag keeps
them (metadata.yaml's custom_data, and one std_msgs/String message on TOPIC
that a repaired bag keeps too). A JSON object of strings; the robot is the
JSON of its flat {dotted key: value}."""
import json

TOPIC = '/hfuzzy_nav/provenance'
CONTROLLER, SCENARIO, ROBOT = 'hfuzzy_nav.controller', 'hfuzzy_nav.scenario', 'hfuzzy_nav.robot'
MAX_BYTES = 1 << 16


def make(controller, scenario, robot_values):
    return json.dumps({CONTROLLER: controller, SCENARIO: scenario,
                       ROBOT: json.dumps(robot_values, sort_keys=True)}, sort_keys=True)


def parse(text):
    """{key: value} of a provenance text; ValueError naming what is wrong."""
    if len(text) > MAX_BYTES:
        raise ValueError(f'over {MAX_BYTES} bytes')
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise ValueError(f'not JSON ({exc})') from None
    if not isinstance(data, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                             for k, v in data.items()):
        raise ValueError('must be a JSON object of strings')
    return data


def robot_values(data):
    """The flat robot values a provenance holds, or None."""
    text = data.get(ROBOT)
    if not text:
        return None
    values = json.loads(text)
    return values if isinstance(values, dict) else None
