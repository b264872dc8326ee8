#!/usr/bin/env bash
# Set up .venv with btac_ros and everything it needs; safe to run again.
# Where ROS 2 is already installed and sourced (rclpy importable), its packages are
# used and the PyPI ROS wheels are not installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
extras=test
if ! "$PY" -c 'import rclpy' >/dev/null 2>&1; then
  extras=ros,test
fi
if [ ! -x .venv/bin/python ]; then
  if [ "$extras" = test ]; then
    "$PY" -m venv --system-site-packages .venv
  else
    "$PY" -m venv .venv
  fi
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".[${extras}]" 2>&1 \
  | grep -v "^WARNING: Location '.*' is ignored" || true
.venv/bin/python -c 'import btac_ros, numpy, pybullet, rclpy' 2>/dev/null \
  || { echo "setup failed: btac_ros or a dependency does not import" >&2; exit 1; }
