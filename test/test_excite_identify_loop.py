"""The whole loop over DDS: `excite --sim` on a simulated base with a hidden,
perturbed robot (given to the plant only), then `identify` on the bag: the
perturbed values come back, and what the record cannot determine is named."""
import json
import subprocess
import sys

import yaml

from ros_harness import ROOT
from hfuzzy_nav.core.robot import load_robot

TRUTH = {('left_motor', 'armature_resistance_ohm'): 0.6188,      # +30 %
         ('right_motor', 'armature_resistance_ohm'): 0.3029,
         ('left_motor', 'back_emf_constant_Vs_per_rad'): 0.04845,  # -15 %
         ('right_motor', 'back_emf_constant_Vs_per_rad'): 0.04335,
         ('payload_kg',): 40.0, ('viscous_friction_Nms_per_rad',): 0.1,   # x2
         ('coulomb_friction_Nm',): 1.125}                                   # x1.5


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_excite_then_identify_recovers_a_hidden_robot(tmp_path):
    plant = {}
    for parts, value in TRUTH.items():
        node = plant
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = value
    params = tmp_path / 'hidden.params.yaml'
    params.write_text((ROOT / 'config' / 'hfuzzy_nav.params.yaml').read_text() + '\n'
                      + yaml.safe_dump({'/**/diff_drive_sim': {'ros__parameters': plant}}))
    out = cli('excite', '--sim', '--profile', 'prbs', '--duration', '12', '--params', params,
              '--record', tmp_path / 'bag', '--log-dir', tmp_path / 'logs')
    assert out.returncode == 0, out.stdout + out.stderr
    out = cli('identify', tmp_path / 'bag', '--out', tmp_path / 'robot.yaml', '--json',
              tmp_path / 'id.json')
    assert out.returncode == 0, out.stdout + out.stderr
    print(out.stdout)
    robot = load_robot(tmp_path / 'robot.yaml')
    held = next((line for line in out.stdout.splitlines() if line.startswith('not identifiable')), '')
    for parts, truth in TRUTH.items():
        obj = robot
        for p in parts:
            obj = getattr(obj, p)
        tolerance = 0.10 if parts == ('payload_kg',) else 0.05
        if parts[-1] in held:      # named as not determined by this record: held, not guessed
            continue
        assert abs(obj - truth) <= tolerance * truth, (parts, obj, truth)
    assert 'armature_resistance_ohm' not in held and 'back_emf' not in held
    # The bag says which robot the plant ran (its provenance): identify sets it
    # beside the fit, and for an --sim run that is the hidden truth.
    assert "the robot the run was recorded with" in out.stdout
    report = json.loads((tmp_path / 'id.json').read_text())
    for parts, truth in TRUTH.items():
        assert report['recorded_robot']['.'.join(parts)] == truth
