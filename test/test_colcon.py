"""``colcon build`` makes a real ament_python package that ``ros2 run`` can start.

The package sources are copied into a temporary workspace and built with the colcon from
the test's environment. The installed executables are then found the way ``ros2 run``
finds them: after sourcing ``install/setup.sh``, through the ament index prefix of the
package, at ``<prefix>/lib/btac_ros/<exe>``; both answer ``--help`` and run five lockstep
steps together.
"""
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys

import yaml

from ros_helpers import fresh_domain

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCES = ('package.xml', 'setup.py', 'setup.cfg', 'resource', 'btac_ros', 'config')
EXECUTABLES = ('learner', 'simulator')

# Runs after `. install/setup.sh`: the environment and what ros2 run would find.
FIND = """
import json, os
from ament_index_python.packages import get_package_prefix, get_package_share_directory
import btac_ros
print(json.dumps({'prefix': get_package_prefix('btac_ros'),
                  'share': get_package_share_directory('btac_ros'),
                  'module': btac_ros.__file__, 'env': dict(os.environ)}))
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
        ['bash', '-c', '. install/setup.sh && exec "$0" -c "$1"', sys.executable, FIND],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert found.returncode == 0, found.stderr
    found = json.loads(found.stdout.strip().splitlines()[-1])
    assert pathlib.Path(found['prefix']) == prefix
    assert pathlib.Path(found['share']) == share
    # The sourced workspace shadows the editable install of the source tree.
    assert pathlib.Path(found['module']).is_relative_to(prefix), found['module']
    # A domain of its own: the installed config files name the nodes in the root namespace.
    sourced = dict(found['env'], ROS_DOMAIN_ID=str(fresh_domain()))
    exe = {name: str(pathlib.Path(found['prefix']) / 'lib' / 'btac_ros' / name)
           for name in EXECUTABLES}

    for name in EXECUTABLES:
        result = subprocess.run([exe[name], '--help'], env=sourced, capture_output=True,
                                text=True, timeout=60)
        assert result.returncode == 0, f'{name} --help: {result.stderr}'
        params = yaml.safe_load((ROOT / 'config' / f'{name}.yaml').read_text())
        (node_params,) = [v['ros__parameters'] for v in params.values()]
        for param in node_params:
            assert param in result.stdout, f'{name} --help does not list parameter {param}'

    # A few lockstep steps with the installed executables and the installed config files.
    summary = tmp_path / 'summary.json'
    simulator = subprocess.Popen(
        [exe['simulator'], '--ros-args', '--params-file',
         str(share / 'config' / 'simulator.yaml')],
        env=sourced, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    try:
        learner = subprocess.run(
            [exe['learner'], '--ros-args', '--params-file', str(share / 'config' / 'learner.yaml'),
             '-p', 'max_steps:=5', '-p', f'summary_path:={summary}'],
            env=sourced, capture_output=True, text=True, timeout=60)
    finally:
        os.killpg(simulator.pid, signal.SIGTERM)
        try:
            simulator.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(simulator.pid, signal.SIGKILL)
            simulator.wait()
        sim_err = simulator.stderr.read()
        simulator.stderr.close()
    assert learner.returncode == 0, learner.stderr + sim_err
    assert simulator.returncode == 0, sim_err
    assert json.loads(summary.read_text())['steps'] == 5
