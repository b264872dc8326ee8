"""A live view's options, its Rerun recording and sinks, and the replay of a bag (no rclpy).

``btac view`` and the ``viewer`` node share :func:`add_arguments`; :func:`open_view` makes
the recording: ``--rrd FILE`` writes it, ``--web-port N`` serves the bundled web viewer on
127.0.0.1:N (its URL printed), ``--connect URL`` sends to a running viewer, any together.
:func:`replay` reads an MCAP bag (``btac record``, ``ros2 bag``) through the same
:class:`~btac_ros.view.live.LiveView` calls as the live node.
"""
import argparse
import errno
import os
import socket
import urllib.parse

APPLICATION = 'btac_ros'


class ViewError(ValueError):
    """A bad view option or input; ``str()`` is one line."""


def robot_option(text: str) -> str:
    """Parse ``--robot``: a shipped name or a robot file (loaded: a bad one is one line)."""
    from btac_ros.robots.models import model, spec
    try:
        model(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return spec(text)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--robot', default='a', type=robot_option,
                        help='the robot whose URDF is shown: a, b, c or a robot file (a)')
    parser.add_argument('--namespace', default='', metavar='NS',
                        help="the robot's namespace (default: none)")
    parser.add_argument('--web-port', type=int, default=None, metavar='N',
                        help='serve the web viewer on 127.0.0.1:N and print its URL')
    parser.add_argument('--rrd', metavar='FILE', help='write the recording to FILE (.rrd)')
    parser.add_argument('--connect', metavar='URL',
                        help='send to a running Rerun viewer (e.g. '
                             'rerun+http://127.0.0.1:9876/proxy)')
    parser.add_argument('--bag', metavar='BAG',
                        help='replay an MCAP bag (btac record, ros2 bag) instead of the live '
                             'graph')
    parser.add_argument('--memory-limit', default='1GiB', metavar='SIZE',
                        help="most memory the web viewer's server keeps; the oldest data "
                             'goes first (1GiB)')


def _free(port):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(('127.0.0.1', port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise ViewError(f'--web-port {port}: the port is in use on 127.0.0.1') \
                    from None
            raise ViewError(f'--web-port {port}: {exc.strerror}') from None


def free_port() -> int:
    """Return a TCP port free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def robot_model(robot: str):
    """Return (URDF path, joint names) of a robot: a name or a robot file."""
    from btac_ros.robots.models import model
    m = model(robot)
    return m.urdf, m.joint_names


def check_options(args) -> None:
    """Raise ViewError (one line) for options that cannot work: no sink, a busy port."""
    if not (args.rrd or args.web_port is not None or args.connect):
        raise ViewError('nowhere to show it: give --web-port N, --rrd FILE or --connect URL')
    if args.web_port is not None:
        if not 0 < args.web_port < 65536:
            raise ViewError(f'--web-port must be 1-65535, got {args.web_port}')
        _free(args.web_port)
    if args.rrd and not os.path.isdir(os.path.dirname(os.path.abspath(args.rrd))):
        raise ViewError(f'--rrd {args.rrd}: no such folder')
    if args.bag and not os.path.exists(args.bag):
        raise ViewError(f'--bag {args.bag}: no such bag')


def open_view(args, *, say=print):
    """Return (RecordingStream, LiveView) with the sinks of ``args``; ViewError (one line)."""
    import rerun as rr
    from rerun.sinks import FileSink, GrpcSink
    from btac_ros.view.live import LiveView
    check_options(args)
    rec = rr.RecordingStream(APPLICATION)
    sinks = []
    if args.web_port is not None:
        grpc = rec.serve_grpc(grpc_port=free_port(), server_memory_limit=args.memory_limit)
        rr.serve_web_viewer(web_port=args.web_port, open_browser=False, connect_to=grpc)
        say(f'live view: http://127.0.0.1:{args.web_port}/?url='
            f'{urllib.parse.quote(grpc, safe="")}')
        sinks.append(GrpcSink(grpc))
    if args.rrd:
        sinks.append(FileSink(args.rrd))
    if args.connect:
        sinks.append(GrpcSink(args.connect))
    if args.web_port is None or len(sinks) > 1:
        rec.set_sinks(*sinks)
    urdf, joints = robot_model(args.robot)
    return rec, LiveView(rec, urdf, joints)


def dispatch(view, topics) -> dict:
    """Return {topic: callable(wall, msg)} for ``topics``: [(topic, type, view method)].

    The view methods are :class:`~btac_ros.view.live.LiveView`'s; odometry and a tracked
    pose give their pose to ``base_pose``.
    """
    out = {}
    for topic, _, method in topics:
        if method == 'odometry':
            out[topic] = lambda w, m: view.base_pose(w, m.pose.pose)
        elif method == 'tracked_pose':
            out[topic] = lambda w, m: view.base_pose(w, m.pose)
        else:
            out[topic] = getattr(view, method)
    return out


def replay(bag: str, view, topics) -> int:
    """Log every message of ``bag`` on ``topics`` (as :func:`dispatch`), in order; count them."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    import pathlib
    handlers = dispatch(view, topics)
    path = pathlib.Path(bag)
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for every bad bag
        raise ViewError(f'--bag {bag}: cannot read the bag: {exc}') from None
    n = 0
    try:
        connections = [c for c in reader.connections if c.topic in handlers]
        for connection, stamp, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            handlers[connection.topic](stamp / 1e9, msg)
            n += 1
    finally:
        reader.close()
    return n

