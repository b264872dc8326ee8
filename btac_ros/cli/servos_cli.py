"""``btac servos``: discover and calibrate serial-bus servos (Feetech STS/SCS, Dynamixel X).

``btac servos scan --hardware feetech --port /dev/ttyUSB0`` pings the ids and lists each
servo that answers: id, model, present position in ticks.

``btac servos calibrate --params-file my_driver.yaml`` opens the bus of a ``servo_driver``
parameter file, turns torque off, and asks for each joint in turn to be moved by hand to the
angle of ``joint_low`` and then to that of ``joint_high``, pressing Enter at each (as
LeRobot's range-of-motion recording does). It writes the present positions into the file as
``ticks_low`` and ``ticks_high`` (the other parameters are kept; comments are not).
``--script FILE`` answers the prompts from the lines of FILE instead of the keyboard.
"""
import sys

from btac_ros.drivers import vendors
from btac_ros.cli.args import fail



def id_range(text):
    """Parse ``A-B`` or ``A,B,C`` into a list of bus ids."""
    import argparse
    try:
        if '-' in text:
            a, b = (int(x) for x in text.split('-'))
            ids = list(range(a, b + 1))
        else:
            ids = [int(x) for x in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected A-B or A,B,C, got {text!r}') from None
    if not ids or min(ids) < 0 or max(ids) > 253:
        raise argparse.ArgumentTypeError(f'ids must lie in 0..253, got {text!r}')
    return ids


def add_arguments(parser):
    sub = parser.add_subparsers(dest='action', metavar='ACTION', parser_class=type(parser))
    sub.required = True
    scan = sub.add_parser('scan', help='list the servos on a bus',
                          description='List the ids, models and present positions on a bus.')
    scan.add_argument('--hardware', choices=vendors.NAMES, required=True)
    scan.add_argument('--port', required=True, help='serial port of the bus adapter')
    scan.add_argument('--baudrate', type=int, default=0,
                      help='baud rate (0 = ' + ', '.join(
                          f'{p.default_baud} for {p.name}' for p in vendors.PROTOCOLS.values())
                      + ')')
    scan.add_argument('--ids', type=id_range, default=None,
                      help='ids to ping, A-B or A,B,C (' + ', '.join(
                          f'0-{p.max_id} {p.name}' for p in vendors.PROTOCOLS.values()) + ')')
    cal = sub.add_parser('calibrate', help='record ticks_low and ticks_high by hand',
                         description='Record ticks_low and ticks_high of each joint by hand.')
    cal.add_argument('--params-file', required=True, metavar='YAML',
                     help='a servo_driver parameter file (hardware feetech or dynamixel); '
                          'ticks_low and ticks_high are written into it')
    cal.add_argument('--script', metavar='FILE', default=None,
                     help='answer the prompts from the lines of FILE (no person needed)')


def run(args):
    return scan(args) if args.action == 'scan' else calibrate(args)


def scan(args):
    from btac_ros.drivers.hardware import open_bus_port, StartupError
    protocol = vendors.protocol(args.hardware)
    baud = args.baudrate or protocol.default_baud
    ids = args.ids or list(range(protocol.max_id + 1))
    try:
        bus = open_bus_port(protocol, args.port, baud, {})
    except StartupError as exc:
        return fail('servos', exc)
    try:
        found = [(i, bus.ping(i)) for i in ids]
        found = [(i, number) for i, number in found if number is not None]
        print(f'{args.hardware} bus on {args.port} at {baud} baud: {len(found)} servo(s) '
              f'among ids {ids[0]}..{ids[-1]}')
        for i, number in found:
            name = bus.model_name(number)
            present = ''
            if not name.startswith('unknown'):
                bus.models[i] = bus.protocol.models[name]
                got = bus.read_present([i]).get(i)
                present = f', present position {got[0]} ticks' if got else ''
            print(f'  id {i:3d}: {name} (model number {number}){present}')
    finally:
        bus.close()
    return 0


def calibrate(args, ask=None):
    """Record ticks_low/ticks_high by hand; ``ask(prompt)`` returns the answer (tests)."""
    import yaml
    from btac_ros.control.contract import SERVO_DRIVER_NODE
    from btac_ros.control.driver_config import ServoDriverConfig
    from btac_ros.control.params_file import node_values, ParamsFileError
    from btac_ros.core.settings import ConfigError, from_values, param_table
    from btac_ros.drivers.hardware import open_bus_port, StartupError
    try:
        params = node_values(args.params_file, SERVO_DRIVER_NODE, param_table(ServoDriverConfig))
        cfg = from_values(ServoDriverConfig, params)
    except ParamsFileError as exc:
        return fail('servos', f'--params-file: {exc}')
    except ConfigError as exc:
        return fail('servos', f'--params-file: {args.params_file}: {exc}')
    if not cfg.bus:
        return fail('servos', f"--params-file: hardware is {cfg.hardware!r}; calibrate needs "
                              "'feetech' or 'dynamixel'")
    if ask is None:
        ask = script_answers(args.script) if args.script else input
    try:
        bus = open_bus_port(cfg.protocol, cfg.port, cfg.baudrate,
                            dict(zip(cfg.ids, cfg.models)))
    except StartupError as exc:
        return fail('servos', exc)
    low, high = [], []
    try:
        bus.set_torque(list(cfg.ids), False)
        print(f'torque off on servos {list(cfg.ids)}: move each joint by hand')
        for j, (name, i) in enumerate(zip(cfg.joints, cfg.ids)):
            for angle, out in ((cfg.joint_low[j], low), (cfg.joint_high[j], high)):
                try:
                    ask(f'move {name} (id {i}) to {angle:+.3f} rad, then press Enter: ')
                except EOFError:
                    return fail('servos', f'--script: no answer left for {name}')
                got = bus.read_present([i]).get(i)
                if got is None:
                    return fail('servos', f'servo {i} ({name}) does not answer')
                out.append(int(got[0]))
                print(f'  {name}: {angle:+.3f} rad = {got[0]} ticks')
            if low[-1] == high[-1]:
                return fail('servos', f'{name} did not move: the same position ({low[-1]} '
                                      'ticks) at joint_low and joint_high')
    finally:
        bus.close()
    with open(args.params_file, encoding='utf-8') as stream:
        data = yaml.safe_load(stream)
    node = next(v for v in data.values() if isinstance(v, dict) and 'ros__parameters' in v)
    node['ros__parameters'].update(ticks_low=low, ticks_high=high)
    with open(args.params_file, 'w', encoding='utf-8') as stream:
        yaml.safe_dump(data, stream, sort_keys=False, default_flow_style=None)
    print(f'wrote ticks_low {low} and ticks_high {high} into {args.params_file}')
    return 0


def script_answers(path):
    """Return an ``ask`` that answers each prompt with the next line of ``path``."""
    with open(path, encoding='utf-8') as stream:
        lines = iter(stream.read().splitlines())

    def ask(prompt):
        sys.stdout.write(prompt + '\n')
        try:
            return next(lines)
        except StopIteration:
            raise EOFError from None
    return ask
