"""Lint as ament_flake8 and ament_pep257 would (99 columns, pep257), and the import layers."""
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = pathlib.Path(sys.executable).parent


def _tool(name):
    return shutil.which(name, path=str(BIN)) or shutil.which(name)


def test_ruff_clean():
    paths = [p for p in ('btac_ros', 'test', 'benchmarks', 'tools', 'setup.py')
             if (ROOT / p).exists()]
    result = subprocess.run([_tool('ruff'), 'check', '--no-cache', *paths],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def _lint_imports(root):
    # PYTHONPATH: the copy's package, not the installed (editable) one.
    env = {'PATH': str(BIN), 'PYTHONPATH': str(root), 'HOME': str(root)}
    return subprocess.run([_tool('lint-imports'), '--no-cache'], cwd=root, env=env,
                          capture_output=True, text=True)


def test_import_layers_hold():
    result = _lint_imports(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'BROKEN' not in result.stdout


@pytest.mark.parametrize('module, line', [
    ('core/critic.py', 'import rclpy'),
    ('control/safety.py', 'from btac_ros.ros import qos'),
    ('robots/wheel.py', 'from btac_ros.control import safety'),
    ('core/tile_coding.py', 'import pybullet'),
])
def test_a_wrong_way_import_breaks_the_contract(tmp_path, module, line):
    shutil.copytree(ROOT / 'btac_ros', tmp_path / 'btac_ros',
                    ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copy(ROOT / 'setup.cfg', tmp_path / 'setup.cfg')
    path = tmp_path / 'btac_ros' / module
    path.write_text(path.read_text() + f'\n{line}  # noqa\n')
    result = _lint_imports(tmp_path)
    assert result.returncode != 0, result.stdout
    assert 'BROKEN' in result.stdout
