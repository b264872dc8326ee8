"""``btac robot-file``: make, check and use the robot file of your own robot (docs/your_robot.md).

``init URDF --out FILE`` lists every joint of a URDF (or xacro): revolute and prismatic ones
become the robot's servo ``joints``, the others are skipped with their reason; it writes the
robot file with the URDF's limits and prints the links, the total mass and the base link.
``check FILE`` drops the robot on the floor and reports how it rests, whether each joint
reaches its limits, and how far random steps and the gait go
(:mod:`btac_ros.robots.robot_check`); a robot that falls over, sinks or explodes exits 2.
``params FILE --out learner.yaml`` writes the learner node's parameters file for the robot.
Every bad input is one line and exit status 2, and writes nothing.
"""
import os
import pathlib

from btac_ros.cli.args import fail, nonnegative_int, positive_int

COMMAND = 'robot-file'


def package_arg(text):
    """Parse ``NAME=FOLDER`` (a root for ``package://NAME/`` URIs)."""
    import argparse
    name, sep, folder = text.partition('=')
    if not sep or not name or not folder:
        raise argparse.ArgumentTypeError(f'expected NAME=FOLDER, got {text!r}')
    return name, folder


def add_arguments(parser):
    sub = parser.add_subparsers(dest='action', metavar='ACTION', parser_class=type(parser))
    sub.required = True
    init = sub.add_parser('init', help='write a robot file from a URDF or xacro',
                          description='List the joints of a URDF and write its robot file.')
    init.add_argument('urdf', metavar='URDF', help='the .urdf, .xacro or .urdf.xacro file')
    init.add_argument('--out', required=True, metavar='FILE', help='the robot file to write')
    init.add_argument('--name', default=None, help="the robot's name (default: the URDF's)")
    init.add_argument('--package', type=package_arg, action='append', default=[],
                      metavar='NAME=FOLDER', help='a root for package://NAME/ URIs (default: '
                                                  'a folder above the URDF with its package.xml)')
    init.add_argument('--force', action='store_true', help='overwrite FILE')
    check = sub.add_parser('check', help='drop the robot on the floor and report',
                           description='Settle the robot, sweep its joints, walk it.')
    check.add_argument('file', metavar='FILE', help='the robot file')
    check.add_argument('--steps', type=positive_int, default=300,
                       help='random and gait steps (300)')
    check.add_argument('--seed', type=nonnegative_int, default=0, help='seed (0)')
    params = sub.add_parser('params', help="write the learner's parameters file",
                            description="Write the learner node's parameters for the robot.")
    params.add_argument('file', metavar='FILE', help='the robot file')
    params.add_argument('--out', required=True, metavar='FILE',
                        help='the parameters file to write (e.g. learner.yaml)')


def run(args):
    return {'init': init, 'check': check, 'params': params}[args.action](args)


def _writable(out, force=True):
    out = pathlib.Path(out)
    if out.is_dir():
        return f'--out: {out} is a folder'
    if out.exists() and not force:
        return f'--out: {out} exists (--force overwrites it)'
    if not out.parent.is_dir():
        return f'--out: no folder {out.parent}'
    return None


def _yaml_list(values):
    return '[' + ', '.join(f'{v:g}' if isinstance(v, float) else str(v) for v in values) + ']'


def robot_file_text(info, name, out, packages):
    """Return the text of a new robot file for URDF ``info``, written at ``out``."""
    from btac_ros.robots.robot_file import default_layout
    from btac_ros.robots.urdf_file import SERVO_TYPES
    servos = [j for j in info.joints if j.type in SERVO_TYPES and j.lower is not None
              and j.upper is not None and j.lower < j.upper]
    folder = out.resolve().parent
    lines = [f'# Robot file of {info.source.name} (btac robot-file init; docs/your_robot.md).',
             '# Check the servo joints, their ranges and the servo speed and torque below.',
             f'name: {name}',
             f'urdf: {os.path.relpath(info.source, folder)}']
    if packages:
        lines.append('packages: {' + ', '.join(f'{k}: {os.path.relpath(v, folder)}'
                                               for k, v in packages.items()) + '}')
    lines += [f'joints: {_yaml_list(j.name for j in servos)}',
              f'joint_low: {_yaml_list(j.lower for j in servos)}',
              f'joint_high: {_yaml_list(j.upper for j in servos)}',
              'positions: 8']
    for key, attr, what in (('max_speed', 'velocity', 'speed in rad/s'),
                            ('max_torque', 'effort', 'torque in N m')):
        values = [getattr(j, attr) for j in servos]
        if all(v is not None and v > 0 for v in values):
            from btac_ros.robots.robot_file import PLACEHOLDERS
            print(f'warning: {key} {min(values):g} comes from the URDF <limit {attr}> '
                  f"(exporters write placeholders: {PLACEHOLDERS}); set your servo's {what} "
                  f'in {out}')
            lines += [f"# From the URDF's <limit {attr}>: exporters write placeholders; "
                      f"set your servo's {what}.", f'{key}: {min(values):g}']
        else:
            lines.append(f"# {key}: the URDF has no <limit {attr}>: set your servo's {what}.")
    lines += ['physics_hz: 240', f'tree_layout: {default_layout(len(servos))}',
              '# gait: [[...], ...]   # optional: a hand-written gait, one pose per 0.2 s step',
              'self_collision: false']
    return '\n'.join(lines) + '\n', servos


def init(args):
    from btac_ros.robots.robot_file import MAX_JOINTS
    from btac_ros.robots.urdf_file import read_urdf, SKIP_REASONS, SERVO_TYPES, UrdfError
    out = pathlib.Path(args.out)
    problem = _writable(out, args.force)
    if problem:
        return fail(COMMAND, problem)
    packages = {name: pathlib.Path(folder).resolve() for name, folder in args.package}
    try:
        info = read_urdf(args.urdf, packages)
    except UrdfError as exc:
        return fail(COMMAND, exc)
    name = args.name or info.name
    text, servos = robot_file_text(info, name, out, packages)
    if not servos:
        return fail(COMMAND, f'{args.urdf}: no revolute or prismatic joint with limits: '
                             'nothing for a servo to drive')
    if len(servos) > MAX_JOINTS:
        return fail(COMMAND, f'{args.urdf}: {len(servos)} servo joints, at most {MAX_JOINTS}')
    print(f'URDF {info.source}: robot {info.name}, {len(info.links)} links, total mass '
          f'{info.total_mass:.3f} kg, base link {info.base}, {info.meshes} mesh(es)')
    for link, mass in info.links.items():
        print(f'  link {link:20s} ' + ('no <inertial>' if mass is None else f'{mass:.4f} kg'))
    for j in info.joints:
        if j in servos:
            limits = f'[{j.lower:g}, {j.upper:g}] {"rad" if j.type == "revolute" else "m"}'
            extra = ', '.join(f'{k} {v:g}' for k, v in (('effort', j.effort),
                                                         ('velocity', j.velocity))
                              if v is not None)
            print(f'  joint {j.name:20s} {j.type}: servo, {limits}'
                  + (f', {extra}' if extra else ''))
        else:
            reason = SKIP_REASONS.get(j.type, f'{j.type}: not a servo') \
                if j.type not in SERVO_TYPES else f'{j.type} without <limit lower upper>'
            print(f'  joint {j.name:20s} skipped ({reason})')
    out.write_text(text)
    print(f'wrote {out}: {len(servos)} servo joints; next: btac robot-file check {out}')
    return 0


def check(args):
    from btac_ros.robots.models import model
    from btac_ros.robots.robot_check import check_robot, RobotCheckError
    try:
        m = model(args.file)
        report = check_robot(m, args.steps, args.seed)
    except (ValueError, RobotCheckError) as exc:
        return fail(COMMAND, f'{args.file}: {exc}')
    for line in report.lines(m.name, args.steps):
        print(line)
    return 0


def params(args):
    from btac_ros.control.learner_config import robot_params
    from btac_ros.core.settings import param_yaml
    from btac_ros.robots.models import model
    problem = _writable(args.out)
    if problem:
        return fail(COMMAND, problem)
    try:
        m = model(args.file)
    except ValueError as exc:
        return fail(COMMAND, exc)
    text = param_yaml('learner', robot_params(m),
                      f'Learner parameters for robot {m.name}, from its robot file '
                      f'{args.file}:\n  learner --ros-args --params-file {args.out}')
    pathlib.Path(args.out).write_text(text)
    print(f'wrote {args.out}: the learner parameters of robot {m.name} ({m.n_joints} joints)')
    return 0
