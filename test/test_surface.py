"""`hfuzzy-nav surface`: control surfaces as PNG heat maps and CSV grids."""
import csv
import subprocess
import sys

import pytest

from hfuzzy_nav.core.presets import load_preset
from ros_harness import ROOT


def test_surfaces_are_written_and_match_the_rule_base(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'hfuzzy_nav.cli', 'surface', '--controller', 'paper',
                          '--out', tmp_path], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
    for name in ('steering_v_d.png', 'steering_w_d.png', 'linear_loop.png', 'angular_loop.png'):
        assert (tmp_path / name).read_bytes()[:4] == b'\x89PNG'
    rows = list(csv.DictReader(open(tmp_path / 'steering_surface.csv')))
    assert len(rows) == 121 * 121
    system = load_preset('paper').steering_system
    for row in rows[::997]:
        v, w = system.evaluate(float(row['phi_rad']), float(row['d_e_m']))
        assert float(row['v_d_mps']) == pytest.approx(v, abs=1e-8)
        assert float(row['w_d_radps']) == pytest.approx(w, abs=1e-8)
    loop = list(csv.DictReader(open(tmp_path / 'linear_loop_surface.csv')))
    assert set(loop[0]) == {'e_mps', 'de_mps_per_sample', 'correction_V'}
    # A positive error with no change asks for more voltage, a negative one for less.
    by = {(float(r['e_mps']), float(r['de_mps_per_sample'])): float(r['correction_V']) for r in loop}
    assert by[(0.2, 0.0)] > 0.0 > by[(-0.2, 0.0)]
