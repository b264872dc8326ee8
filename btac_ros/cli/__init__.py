"""The ``btac`` command: one sub-command per job, each a module of this package.

A sub-command module exposes ``add_arguments(parser)`` and ``run(args) -> int``.
Modules are imported only when their sub-command runs, so ``btac puddle`` never
loads rclpy or pybullet.
"""
import argparse
import importlib
import sys

SUMMARY = 'The btac command: one sub-command per job.'  # --help (also under python -OO)
COMMANDS = {
    'puddle': ('btac_ros.cli.puddle_cli', 'Reproduce the puddle-world figures.'),
    'robot': ('btac_ros.cli.robot_cli', 'Reproduce Fig. 14 on the simulated robots.'),
    'robot-file': ('btac_ros.cli.robot_file_cli',
                   "Make, check and use your own robot's robot file from its URDF."),
    'pretrain': ('btac_ros.cli.pretrain_cli',
                 'Learn on randomized simulated robots; write a checkpoint.'),
    'sweep': ('btac_ros.cli.sweep_cli', 'Sensitivity of the learners to their rates.'),
    'graph': ('btac_ros.cli.graph', 'Run learner and simulator nodes as a ROS 2 graph.'),
    'check-driver': ('btac_ros.cli.check_driver_cli',
                     'Check a robot driver against the contract.'),
    'record': ('btac_ros.cli.record', 'Record topics as a rosbag2 bag (MCAP).'),
    'servos': ('btac_ros.cli.servos_cli',
               'Scan and calibrate Feetech or Dynamixel serial-bus servos.'),
    'plot': ('btac_ros.cli.bag_plot', 'Learning curve and reward histogram of a bag.'),
    'view': ('btac_ros.cli.view_cli', 'Watch a graph (or a bag) live in Rerun.'),
}


class OneLineParser(argparse.ArgumentParser):
    """Argument parser whose errors are one line on stderr and exit status 2."""

    def error(self, message):
        sys.stderr.write(f'{self.prog}: error: {message}\n')
        sys.exit(2)


def build_parser(argv):
    parser = OneLineParser(prog='btac', description=SUMMARY)
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', parser_class=OneLineParser)
    sub.required = True
    wanted = argv[0] if argv else None
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == wanted:
            importlib.import_module(module).add_arguments(p)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(argv).parse_args(argv)
    module = importlib.import_module(COMMANDS[args.command][0])
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
