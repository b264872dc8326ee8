"""``colcon build`` makes a real ament_python package that ``ros2 run`` can start.

The package sources are copied into a temporary workspace and built with the colcon from
the test's environment. The installed executables are then found the way ``ros2 run``
finds them: after sourcing ``install/setup.sh``, through the ament index prefix of the
package, at ``<prefix>/lib/btac_ros/<exe>``.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = ('package.xml', 'setup.py', 'setup.cfg', 'resource', 'btac_ros', 'config')
EXECUTABLES = ('learner', 'simulator')

# Runs after `. install/setup.sh`, prints what ros2 run would find and what it gives.
FIND_AND_RUN = """
import json, os, subprocess, sys
from ament_index_python.packages import get_package_prefix, get_package_share_directory
import btac_ros
prefix = get_package_prefix('btac_ros')
out = {'prefix': prefix, 'share': get_package_share_directory('btac_ros'),
       'module': btac_ros.__file__, 'runs': {}}
for exe in sys.argv[1:]:
    r = subprocess.run([os.path.join(prefix, 'lib', 'btac_ros', exe), '--help'],
                       capture_output=True, text=True, timeout=60)
    out['runs'][exe] = [r.returncode, r.stdout, r.stderr]
print(json.dumps(out))
"""


def colcon_executable():
    colcon = pathlib.Path(sys.executable).with_name('colcon')
    return str(colcon) if colcon.exists() else shutil.which('colcon')


def shebang(path):
    return pathlib.Path(path).read_text().splitlines()[0][2:].strip()


def test_colcon_build_installs_a_package_ros2_run_can_start(tmp_path):
    colcon = colcon_executable()
    assert colcon, 'colcon is a test dependency (pip install -e .[test])'
    src = tmp_path / 'src' / 'btac_ros'
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns('__pycache__', '*.egg-info')
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=ignore)
        else:
            shutil.copy2(path, src / name)

    env = os.environ.copy()
    env['COLCON_HOME'] = str(tmp_path / 'colcon_home')   # no user defaults or mixins
    build = subprocess.run([colcon, 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=120)
    assert build.returncode == 0, build.stdout + build.stderr

    prefix = tmp_path / 'install' / 'btac_ros'
    share = prefix / 'share' / 'btac_ros'
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'btac_ros').is_file()
    assert (share / 'package.xml').read_bytes() == (ROOT / 'package.xml').read_bytes()
    configs = sorted(p.name for p in (ROOT / 'config').glob('*.yaml'))
    assert {'learner.yaml', 'simulator.yaml'} <= set(configs)
    for name in configs:
        assert (share / 'config' / name).is_file(), name
    for urdf in (ROOT / 'btac_ros' / 'robots' / 'urdf').glob('*.urdf'):
        assert (share / 'urdf' / urdf.name).is_file(), urdf.name
    for exe in EXECUTABLES:
        script = prefix / 'lib' / 'btac_ros' / exe
        assert script.is_file() and os.access(script, os.X_OK), exe
        # colcon writes the interpreter it runs under; it must be one with our dependencies.
        interpreter = shebang(script)
        assert interpreter == shebang(colcon), interpreter

    found = subprocess.run(
        ['bash', '-c', '. install/setup.sh && code=$1 && shift && exec "$0" -c "$code" "$@"',
         sys.executable,
         FIND_AND_RUN, *EXECUTABLES],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert found.returncode == 0, found.stderr
    found = json.loads(found.stdout.strip().splitlines()[-1])
    assert pathlib.Path(found['prefix']) == prefix
    assert pathlib.Path(found['share']) == share
    # The sourced workspace shadows the editable install of the source tree.
    assert pathlib.Path(found['module']).is_relative_to(prefix), found['module']
    for exe in EXECUTABLES:
        status, stdout, stderr = found['runs'][exe]
        assert status == 0, f'{exe} --help: {stderr}'
        params = yaml.safe_load((ROOT / 'config' / f'{exe}.yaml').read_text())
        (node_params,) = [v['ros__parameters'] for v in params.values()]
        for name in node_params:
            assert name in stdout, f'{exe} --help does not list parameter {name}'
