"""marker_tracker node: one-line start-up errors; the pose it publishes from the camera."""
import subprocess

import pytest

from ros_helpers import child_env, fresh_domain, node_argv

FAULTS = {
    'no device': ({'device': '/dev/btac-no-camera', 'camera_matrix':
                   '[300.0, 0.0, 160.0, 0.0, 300.0, 120.0, 0.0, 0.0, 1.0]'},
                  "invalid parameter 'device': cannot open the camera /dev/btac-no-camera"),
    'no matrix': ({'device': '/dev/video0'},
                  "invalid parameter 'camera_matrix': is needed with device"),
    'few markers': ({'floor_markers': '[10.0, 0.0, 0.0, 11.0, 1.0, 0.0]'},
                    "invalid parameter 'floor_markers': must be id, x, y per marker"),
    'robot id on the floor': ({'marker_id': 10},
                              "invalid parameter 'floor_markers': ids must be distinct"),
}


@pytest.mark.parametrize('fault', FAULTS)
def test_a_bad_start_is_one_line_and_exit_2(tmp_path, fault):
    params, line = FAULTS[fault]
    out = subprocess.run(node_argv('marker_tracker_node', **params),
                         env=child_env(fresh_domain(), tmp_path), capture_output=True,
                         text=True, timeout=60)
    lines = (out.stdout + out.stderr).strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1, out.stdout + out.stderr
    assert lines[0].startswith(f'marker_tracker: {line}'), lines
