"""launching/launcher.py without processes: what a node's exit status when
stopped means to a run."""
import signal

import pytest

from hfuzzy_nav.core.errors import HfuzzyError
from hfuzzy_nav.launching.launcher import check_stopped
from hfuzzy_nav.ros.graph import TEARDOWN_HUNG_EXIT


def test_clean_and_interrupted_exits_pass_and_a_hung_teardown_is_a_warning(tmp_path):
    said = []
    check_stopped({'odometry': 0, 'diff_drive_sim': -signal.SIGINT,
                   'fuzzy_steering': TEARDOWN_HUNG_EXIT}, tmp_path, said.append)
    assert said == [f'warning: node fuzzy_steering hung tearing DDS down after its cleanup, and '
                    f'exited without it (stacks in {tmp_path / "fuzzy_steering.log"})']


@pytest.mark.parametrize('code', [1, 2, -signal.SIGKILL, None])
def test_any_other_status_fails_the_run_naming_the_node_and_its_log(tmp_path, code):
    with pytest.raises(HfuzzyError, match=rf'node velocity_controller exited with status {code} '
                                          rf'when stopped \(log: .*velocity_controller.log\)'):
        check_stopped({'odometry': 0, 'velocity_controller': code}, tmp_path, print)


def test_an_exempt_node_may_end_as_it_likes(tmp_path):
    check_stopped({'excitation': 4, 'odometry': 0}, tmp_path, print, exempt=('excitation',))
