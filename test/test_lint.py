"""Lint as ament_flake8 and ament_pep257 would: 99 columns, pep257 docstrings."""
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which('ruff') or str(pathlib.Path(sys.executable).with_name('ruff'))
    paths = [p for p in ('btac_ros', 'test', 'benchmarks', 'setup.py') if (ROOT / p).exists()]
    result = subprocess.run([ruff, 'check', '--no-cache', *paths],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
