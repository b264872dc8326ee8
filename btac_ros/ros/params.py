"""Node parameters from a table of :class:`btac_ros.control.config.Param`; ``--help``."""
from rcl_interfaces.msg import ParameterDescriptor


def wants_help(argv):
    """Return True when ``--help`` or ``-h`` comes before any ``--ros-args``."""
    for arg in argv:
        if arg == '--ros-args':
            return False
        if arg in ('-h', '--help'):
            return True
    return False


def help_text(prog, params, yaml_name, summary):
    """Return the ``--help`` text: usage and every parameter with its default."""
    width = max(len(p.name) for p in params)
    lines = [f'usage: {prog} [--help] [--ros-args -p NAME:=VALUE ... '
             f'--params-file config/{yaml_name}]', '', summary, '', 'parameters (default):']
    for p in params:
        lines.append(f'  {p.name:<{width}}  {p.description} ({p.default!r})')
    return '\n'.join(lines) + '\n'


def declare(node, params):
    """Declare every parameter (dynamically typed; the config validates) and return values."""
    values = {}
    for p in params:
        descriptor = ParameterDescriptor(description=p.description, dynamic_typing=True)
        param = node.declare_parameter(p.name, p.default, descriptor)
        value = param.value
        # Array parameters come back as array.array or list; the configs take lists.
        if value is not None and not isinstance(value, (str, bytes, bool, int, float)):
            value = list(value)
        values[p.name] = value
    return values
