"""A node's parameters file and ``-p`` overrides, checked before rclpy sees them.

rclpy takes a ``--params-file`` as it is: a key that no node declares, or a section that
matches no node, is dropped without a word, and a missing or malformed file ends in a
traceback. On a robot a silent typo in a limit is a safety problem, so every node (and
``btac check-driver`` / ``btac graph --params-file``) checks the file first against the
node's own parameter table (:func:`btac_ros.core.settings.param_table` of its config, the
same table ``--help`` and ``config/*.yaml`` come from):

* a file that is missing, unreadable or not YAML, or not a parameters file;
* a section that is not ``/**``, this node's name (with its namespace, as rcl matches it:
  ``*`` one name, ``**`` any) or another btac_ros node's;
* a section that names this node in another namespace (rcl would drop it);
* a key (or ``-p NAME:=VALUE``) that is not a parameter of this node;
* a file with no section for this node at all.

Each is one line (:class:`ParamsFileError`) naming the file, and the closest valid name
where there is one. Types and ranges stay the config's (``from_values``).
"""
from difflib import get_close_matches
import re

from btac_ros.control.contract import NODES
from btac_ros.core.settings import read_yaml

ROS_BUILTIN = ('use_sim_time', 'start_type_description_service')
"""Parameters rclpy declares on every node."""
ROS_PREFIXES = ('qos_overrides.',)
"""Parameter name prefixes rclpy reads for itself."""
PARAMS_KEY = 'ros__parameters'


class ParamsFileError(ValueError):
    """A bad parameters file or override; ``str()`` is one line."""


def _close(name, choices):
    match = get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{match[0]}'?" if match else ''


def load_yaml(path):
    """Return the YAML document in ``path``; ParamsFileError (one line) if it cannot be read."""
    try:
        return read_yaml(path, missing='no such parameters file')
    except ValueError as exc:
        raise ParamsFileError(f'{path}: {exc}') from None


def flatten(params, prefix=''):
    """Return ``{dotted name: value}`` of a ``ros__parameters`` mapping (rcl's nesting)."""
    flat = {}
    for key, value in params.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, f'{name}.'))
        else:
            flat[name] = value
    return flat


def sections(doc, path):
    """Return ``[(section name, {parameter: value})]`` of a parameters file document.

    Nested keys above ``ros__parameters`` are namespaces (``robot1: learner:`` is
    ``/robot1/learner``), as rcl reads them.
    """
    if not isinstance(doc, dict) or not doc:
        raise ParamsFileError(f'{path}: not a parameters file (expected '
                              f'<node>: {PARAMS_KEY}: <name>: <value>)')
    found = []

    def walk(mapping, names):
        for key, value in mapping.items():
            if not isinstance(key, str):
                raise ParamsFileError(f'{path}: section {key!r} is not a node name')
            if key == PARAMS_KEY:
                if not names:
                    raise ParamsFileError(f'{path}: {PARAMS_KEY} needs a node section above it')
                if not isinstance(value, dict):
                    raise ParamsFileError(f"{path}: '{'/'.join(names)}': {PARAMS_KEY} is not "
                                          'a mapping of parameter names to values')
                found.append(('/'.join(names), flatten(value)))
            elif isinstance(value, dict):
                walk(value, names + [key])
            else:
                where = '/'.join(names + [key])
                raise ParamsFileError(f"{path}: '{where}' is not a node section "
                                      f'(expected {where}: {PARAMS_KEY}: ...)')

    walk(doc, [])
    return found


def _pattern(section):
    """Return the regular expression of a section name as rcl matches node names."""
    parts = section.strip('/').split('/')
    regex = ''
    for part in parts:
        if part == '**':
            regex += '(/[^/]+)*'
        else:
            regex += '/' + re.escape(part).replace(r'\*', '[^/]+')
    return re.compile(regex + '$')


def fully_qualified(name, namespace=''):
    """Return ``/namespace/name`` (``/name`` in the root namespace)."""
    namespace = namespace.strip('/')
    return f'/{namespace}/{name}' if namespace else f'/{name}'


def matches(section, fqn):
    """Return True when parameters file section ``section`` applies to node ``fqn``."""
    return bool(_pattern(section).match(fqn))


def check_keys(values, node, params, where):
    """Raise ParamsFileError for the first name in ``values`` that ``node`` does not declare."""
    known = {p.name for p in params} | set(ROS_BUILTIN)
    for key in values:
        if key not in known and not key.startswith(ROS_PREFIXES):
            raise ParamsFileError(f"{where}'{key}' is not a {node} parameter"
                                  f'{_close(key, known)}')


def node_values(path, node, params, name=None, namespace=''):
    """Check parameters file ``path`` for node ``node``; return the values that apply to it.

    ``params`` is the node's :class:`~btac_ros.core.settings.Param` table; ``name`` and
    ``namespace`` are the running node's (``-r __node:=``, ``-r __ns:=``). Sections of
    other btac_ros nodes are left to them; anything else that would be dropped is an error.
    """
    name = name or node
    fqn = fully_qualified(name, namespace)
    values, used = {}, False
    for section, entries in sections(load_yaml(path), path):
        base = section.strip('/').split('/')[-1]
        if matches(section, fqn):
            check_keys(entries, node, params, f'{path}: ')
            values.update(entries)
            used = True
        elif base == name:
            raise ParamsFileError(
                f"{path}: section '{section}' does not apply to the node {fqn}: write "
                f"'{fqn}:' or '/**:'")
        elif base not in NODES and '*' not in base:
            raise ParamsFileError(f"{path}: section '{section}' matches no node"
                                  f'{_close(base, (*NODES, name))}')
    if not used:
        raise ParamsFileError(f'{path}: no section for the node {fqn} (write {name}: or '
                              f'/**: above {PARAMS_KEY})')
    return values


def _yaml_value(override, text):
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise ParamsFileError(f'-p {override}: the value is not valid YAML: {problem}') \
            from None


def _remap(value, node):
    """Return ``(key, value)`` of a remapping that applies to ``node``, or None."""
    if ':=' not in value:
        return None
    key, _, target = value.partition(':=')
    if ':' in key:
        prefix, _, key = key.partition(':')
        if prefix != node:
            return None
    return key, target


def check_ros_args(argv, node, params):
    """Check the ``--params-file`` and ``-p`` arguments of a node's command line.

    Returns the node's name and namespace after ``__node`` / ``__ns`` remappings. Raises
    ParamsFileError (one line) for the first problem.
    """
    name, namespace, files, overrides = node, '', [], []
    args = list(argv)
    inside = False
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside and arg in ('--params-file', '-p', '--param', '-r', '--remap'):
            if i + 1 == len(args):
                raise ParamsFileError(f'{arg} needs a value')
            value = args[i + 1]
            i += 1
            if arg == '--params-file':
                files.append(value)
            elif arg in ('-p', '--param'):
                overrides.append(value)
            else:
                remap = _remap(value, node)
                if remap and remap[0] in ('__node', '__name'):
                    name = remap[1]
                elif remap and remap[0] == '__ns':
                    namespace = remap[1]
        i += 1
    for path in files:
        node_values(path, node, params, name, namespace)
    for override in overrides:
        key, sep, value = override.partition(':=')
        if not sep:
            raise ParamsFileError(f'-p {override}: expected NAME:=VALUE')
        _yaml_value(override, value)
        if ':' in key:
            prefix, _, key = key.partition(':')
            if prefix != name:
                continue
        check_keys([key], node, params, f'-p {override}: ')
    return name, namespace

