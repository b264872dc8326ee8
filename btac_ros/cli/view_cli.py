"""``btac view``: the live view of a graph in Rerun (docs/live_view.md).

With ``--bag`` it replays the bag here (no ROS); otherwise it runs the ``viewer`` node
(:mod:`btac_ros.ros.viewer_node`) as a child with the same options and waits for it.
"""
import subprocess
import sys
import time

from btac_ros.control.contract import viewer_topics
from btac_ros.cli.args import fail
from btac_ros.view import session

NODE = 'btac_ros.ros.viewer_node'


def add_arguments(parser):
    session.add_arguments(parser)


def node_options(args) -> list:
    """Return the viewer node's command-line options of parsed ``args``."""
    out = []
    for flag in ('robot', 'namespace', 'web_port', 'rrd', 'connect', 'memory_limit'):
        value = getattr(args, flag)
        if value not in (None, ''):
            out += [f'--{flag.replace("_", "-")}', str(value)]
    return out


def run(args) -> int:
    if args.bag:
        try:
            rec, view = session.open_view(args)
            n = session.replay(args.bag, view, viewer_topics(args.namespace))
        except session.ViewError as exc:
            return fail('view', str(exc))
        view.close()
        print(f'btac view: replayed {n} messages of {args.bag}')
        if args.web_port is not None:
            print('btac view: serving until Ctrl-C', flush=True)
            try:
                while True:
                    time.sleep(3600)
            except KeyboardInterrupt:
                pass
        return 0
    try:
        session.check_options(args)
    except session.ViewError as exc:
        return fail('view', str(exc))
    node = subprocess.Popen([sys.executable, '-m', NODE, *node_options(args)])
    while True:
        try:
            return node.wait()
        except KeyboardInterrupt:
            continue  # the node got the Ctrl-C too: it closes its recording, then exits
