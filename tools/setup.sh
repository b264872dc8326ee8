#!/usr/bin/env bash
# Set up .venv with btac_ros and everything it needs; safe to run again.
# Where ROS 2 is already installed and sourced (rclpy importable), its packages are
# used and the PyPI ROS wheels are not installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
extras=test,cluster
venv_flags=(--system-site-packages)
if ! "$PY" -c 'import rclpy' >/dev/null 2>&1; then
  extras=ros,test,cluster
  venv_flags=()
fi
[ -x .venv/bin/python ] || "$PY" -m venv "${venv_flags[@]}" .venv
# uv resolves and installs the ~850 MB of wheels about four times faster than pip here.
if [ ! -x .venv/bin/uv ]; then
  .venv/bin/python -m pip install -q --disable-pip-version-check 'uv>=0.9,<0.14' 2>&1 \
    | grep -v "^WARNING: Location '.*' is ignored" || true
fi
if [ -x .venv/bin/uv ]; then
  .venv/bin/uv pip install -q --python .venv/bin/python -e ".[${extras}]"
else
  .venv/bin/python -m pip install -q --disable-pip-version-check -e ".[${extras}]" 2>&1 \
    | grep -v "^WARNING: Location '.*' is ignored" || true
fi
.venv/bin/python -c 'import btac_ros, numpy, pybullet, rclpy' 2>/dev/null \
  || { echo "setup failed: btac_ros or a dependency does not import" >&2; exit 1; }
