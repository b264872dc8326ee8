"""package.xml: an exec_depend for every module the package imports at run time, and no other."""
import ast
import pathlib
import sys
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[1]
# Top-level module -> its key in package.xml (docs/packaging.md says which are checked).
KEYS = {
    'rclpy': 'rclpy', 'rcl_interfaces': 'rcl_interfaces', 'lifecycle_msgs': 'lifecycle_msgs',
    'sensor_msgs': 'sensor_msgs', 'std_msgs': 'std_msgs', 'std_srvs': 'std_srvs',
    'rosgraph_msgs': 'rosgraph_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
    'nav_msgs': 'nav_msgs', 'geometry_msgs': 'geometry_msgs', 'xacro': 'xacro',
    'numpy': 'python3-numpy', 'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm', 'cv2': 'python3-opencv', 'serial': 'python3-serial',
    'evdev': 'python3-evdev', 'numba': 'python3-numba', 'smbus2': 'python3-smbus2',
    'gpiozero': 'python3-gpiozero', 'gymnasium': 'python3-gymnasium-pip',
    'pybullet': 'python3-pybullet-pip', 'mcap': 'python3-mcap-pip',
    'rosbags': 'python3-rosbags-pip',
}
# Optional extras of setup.py, imported only where they are used: not exec_depends.
OPTIONAL = {'rerun': 'view', 'scservo_sdk': 'servos', 'dynamixel_sdk': 'servos',
            'stable_baselines3': 'peers', 'ray': 'cluster'}


def imported_modules():
    """Return the top-level modules btac_ros imports, outside the standard library."""
    found = set()
    for path in (ROOT / 'btac_ros').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
            elif isinstance(node, ast.Call) and getattr(node.func, 'attr', '') == \
                    'import_module' and node.args and isinstance(node.args[0], ast.Constant):
                found.add(node.args[0].value.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and m != 'btac_ros'}


def exec_depends():
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {e.text for e in root.findall('exec_depend')}


def test_every_runtime_import_has_its_exec_depend_and_there_are_no_others():
    modules = imported_modules()
    unknown = modules - set(KEYS) - set(OPTIONAL)
    assert not unknown, f'imports without a package.xml key: {sorted(unknown)}'
    wanted = {KEYS[m] for m in modules if m in KEYS}
    assert exec_depends() == wanted, (sorted(exec_depends() - wanted),
                                      sorted(wanted - exec_depends()))
