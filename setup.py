"""Packaging for btac_ros: an ament_python package that also installs with plain pip."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'btac_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={package_name: ['robots/urdf/*.urdf', 'robots/urdf/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/urdf', glob('btac_ros/robots/urdf/*.urdf')
         + glob('btac_ros/robots/urdf/*.yaml')),
    ],
    python_requires='>=3.10',
    # Bounded so that a later major release cannot silently change the set-up.
    install_requires=[
        'numpy>=1.26,<2.5',
        'numba>=0.60,<0.70',
        'gymnasium>=1.0,<1.5',
        'matplotlib>=3.8,<3.12',
        'tqdm>=4.66,<5',
        'pybullet>=3.2.6,<3.3',
        'PyYAML>=6.0,<7',
        # A user's robot is often xacro (robot files, btac_ros.robots.urdf_file): ROS's own
        # xacro, pure Python on PyPI, rather than a macro expander of our own.
        'xacro>=2.1,<3',
        # rosbag2 (format 9, MCAP) writer and reader in pure Python: `btac record` and
        # `btac plot` work on installs without `ros2 bag`. Only its public API is used.
        'rosbags>=0.11.9,<1',
        # The recorder's crash-safe journal (chunk size, flush) and the reading of a bag cut
        # by a kill: the MCAP format's own reference library, in pure Python.
        'mcap>=1.6,<2',
        # The servo_driver node (btac_ros.drivers): the PCA9685 over I2C, the wheel encoder on
        # GPIO or a serial line. Small and pure Python, so the mock mode runs in CI too.
        'smbus2>=0.5,<0.7',
        'gpiozero>=2.0,<2.1',
        'pyserial>=3.5,<3.6',
        # The marker tracker (btac_ros.vision): OpenCV's ArUco detector and solvePnP, the
        # standard for fiducial markers, rather than a detector of our own; headless build.
        'opencv-python-headless>=4.8,<6',
        # The gamepad node (btac_ros.drivers.gamepad): the Linux input subsystem's own
        # Python binding (it also makes the virtual pad the tests drive through uinput),
        # rather than parsing /dev/input ourselves. Built from source: needs linux/input.h.
        'evdev>=1.6,<3; sys_platform == "linux"',
    ],
    extras_require={
        # `btac sweep` / `btac robot --executor ray`: runs on a Ray cluster (optional).
        'cluster': ['ray>=2.40,<3'],
        # Other agents on the same robot (docs/gymnasium.md): Stable-Baselines3 through
        # btac_ros.gym.RosRobotEnv. Not in [test]: its torch wheels are too big for CI.
        'peers': ['stable-baselines3>=2.3,<3'],
        # ROS 2 Jazzy from PyPI wheels; skipped where ROS 2 is already installed.
        'ros': [
            'ros-jazzy-rclpy>=7.1.6,<7.2',
            'ros-jazzy-common-interfaces>=5.3.6,<5.4',
            'ros-jazzy-rmw-fastrtps-cpp>=8.4.3,<8.5',
        ],
        # Serial-bus servos (btac_ros.drivers.bus_client): the vendors' own SDKs, Robotis
        # dynamixel-sdk (protocol 2.0) and Feetech's scservo_sdk (the one LeRobot uses).
        'servos': ['dynamixel-sdk>=4.1,<5', 'feetech-servo-sdk>=1.0,<2'],
        # The live view (btac view, btac_ros.view): Rerun's SDK, whose wheel bundles the web
        # viewer (offline) and loads URDFs; open source, no sign-in, unlike Foxglove's app.
        'view': ['rerun-sdk>=0.47,<0.48'],
        'test': [
            'dynamixel-sdk>=4.1,<5',
            'feetech-servo-sdk>=1.0,<2',
            'pytest>=8,<10',
            'pytest-timeout>=2.3,<3',
            'rerun-sdk>=0.47,<0.48',
            # The browser test drives the system Chromium (Debian's package) through it.
            'playwright>=1.40,<2',
            'ruff==0.17.7',
            # Checks the layer contracts in setup.cfg (test/test_lint.py).
            'import-linter>=2.1,<3',
            # Checks the public API's type hints (test/test_types.py): the reference checker.
            'mypy>=1.10,<2',
            'colcon-core>=0.21,<0.22',
            'colcon-ros>=0.5,<0.6',
            'colcon-common-extensions>=0.3,<0.4',
        ],
    },
    zip_safe=True,
    maintainer='btac_ros developers',
    maintainer_email='btac-ros@example.com',
    description='Binary-tree actor-critic for robot-in-the-loop reinforcement learning.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'learner = btac_ros.ros.learner_node:main',
            'simulator = btac_ros.ros.simulator_node:main',
            'servo_driver = btac_ros.ros.servo_driver_node:main',
            'recorder = btac_ros.ros.recorder_node:main',
            'marker_tracker = btac_ros.ros.marker_tracker_node:main',
            'gamepad = btac_ros.ros.gamepad_node:main',
            'viewer = btac_ros.ros.viewer_node:main',
            'btac = btac_ros.cli:main',
        ],
    },
)
