"""Test-wide set-up: every ROS process a test starts stays on loopback in its own domain."""
import os
import random
import tempfile

_LOG_DIR = tempfile.mkdtemp(prefix='btac_test_roslog_')

# One domain per test run (1-90), inherited by every child process a test starts.
os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 90))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_LOG_DIR'] = _LOG_DIR
os.environ.setdefault('MPLBACKEND', 'Agg')
