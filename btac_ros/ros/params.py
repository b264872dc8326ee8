"""Node parameters from a table of :class:`btac_ros.core.settings.Param`; ``--help``.

Parameters that are not ``live`` are declared read-only: setting one on a running node is
rejected (rclpy's reason names it); the node applies live ones itself (see its callback).
"""
from rcl_interfaces.msg import ParameterDescriptor

READ_ONLY = 'read-only while the node runs: restart it to change this'
LIVE = 'live: a running node takes a new value at its next step'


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
             f'--params-file config/{yaml_name}]', '', summary, '',
             'parameters (default; * = live, may change while running):']
    for p in params:
        mark = '*' if p.live else ' '
        lines.append(f' {mark}{p.name:<{width}}  {p.description} ({p.default!r})')
    return '\n'.join(lines) + '\n'


def plain(value):
    """Return a parameter value as the configs take it (lists for arrays)."""
    if value is not None and not isinstance(value, (str, bytes, bool, int, float)):
        return list(value)
    return value


def on_live_parameter(node, name, check, apply):
    """Take new values of the live parameter ``name``: ``apply(check(value))``.

    A ConfigError of ``check`` refuses the value with its reason; other parameters pass.
    """
    from rcl_interfaces.msg import SetParametersResult
    from btac_ros.core.settings import ConfigError

    def callback(params):
        for p in params:
            if p.name == name:
                try:
                    apply(check(plain(p.value)))
                except ConfigError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)
    node.add_on_set_parameters_callback(callback)


def declare(node, params):
    """Declare every parameter (dynamically typed; the config validates) and return values.

    Only ``live`` parameters may be set afterwards; the others are read-only.
    """
    values = {}
    for p in params:
        descriptor = ParameterDescriptor(
            description=p.description, dynamic_typing=True, read_only=not p.live,
            additional_constraints=LIVE if p.live else READ_ONLY)
        param = node.declare_parameter(p.name, p.default, descriptor)
        values[p.name] = plain(param.value)
    return values
