"""A minimal rclpy lockstep ping-pong: the graph's messages and QoS, no physics, no learning.

Role ``sim`` publishes a JointState (the robot's joint names, stamped), an Int32 and a
/clock (reliable, depth 10, as the simulator node) and waits for the answer; role
``learner`` subscribes to both sensors (sensor-data QoS) and to /clock (as use_sim_time
does), and answers each pair with a Float64MultiArray of N values tagged
``lockstep:<ns>`` (reliable). Both spin an EventsExecutor, as the nodes do. The sim role
prints the round trips per second after ``--rounds`` (first 100 excluded).

    python benchmarks/ros_pingpong.py --role learner &
    python benchmarks/ros_pingpong.py --role sim --rounds 3000
"""
import argparse
import array
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Int32, MultiArrayDimension

from btac_ros.control import contract as c
from btac_ros.control.lockstep import make_tag
from btac_ros.ros.qos import CLOCK_QOS, RELIABLE_QOS as RELIABLE, SENSOR_QOS

WARMUP = 100


def sim(node, executor, args):
    js, enc, clock = JointState(), Int32(), Clock()
    js.name = [f'joint{j + 1}' for j in range(args.joints)]
    pubs = [node.create_publisher(t, n, RELIABLE) for t, n in
            ((JointState, c.JOINT_STATES.name), (Int32, c.WHEEL_ENCODER.name),
             (Clock, c.CLOCK.name))]
    state = {'n': 0, 't0': None}
    done = Future()

    def publish():
        ns = state['n'] * 200_000_000
        sec, nanosec = divmod(ns, 1_000_000_000)
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
        js.position = array.array('d', [0.1] * args.joints)
        enc.data = state['n']
        clock.clock.sec, clock.clock.nanosec = sec, nanosec
        for pub, msg in zip(pubs, (js, enc, clock)):
            pub.publish(msg)

    def on_command(msg):
        state['n'] += 1
        if state['n'] == WARMUP:
            state['t0'], state['c0'] = time.monotonic(), time.process_time()
        if state['n'] >= args.rounds + WARMUP:
            rate = args.rounds / (time.monotonic() - state['t0'])
            cpu = (time.process_time() - state['c0']) / args.rounds * 1e3
            print(f'{rate:.1f} round trips/s ({1e3 / rate:.3f} ms each); sim-role CPU '
                  f'{cpu:.3f} ms per round trip', flush=True)
            done.set_result(rate)
            return
        publish()
    node.create_subscription(Float64MultiArray, c.COMMANDS.name, on_command, RELIABLE)
    executor = executor()  # after the entities, as the nodes' runner does
    executor.add_node(node)
    while pubs[0].get_subscription_count() == 0 or pubs[1].get_subscription_count() == 0:
        time.sleep(0.05)
    time.sleep(0.5)
    while not done.done():
        publish()  # again if the first one went before the learner's reader matched
        executor.spin_until_future_complete(done, timeout_sec=1.0)


def learner(node, executor, args):
    cmd = Float64MultiArray()
    cmd.layout.dim = [MultiArrayDimension(label='', size=args.joints, stride=args.joints)]
    pub = node.create_publisher(Float64MultiArray, c.COMMANDS.name, RELIABLE)
    state = {'stamp': None}

    def on_js(msg):
        state['stamp'] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    def on_enc(msg):
        if state['stamp'] is None:
            return
        cmd.layout.dim[0].label = make_tag(state['stamp'])
        cmd.data = array.array('d', [0.0] * args.joints)
        pub.publish(cmd)
        state['stamp'] = None
    node.create_subscription(JointState, c.JOINT_STATES.name, on_js, SENSOR_QOS)
    node.create_subscription(Int32, c.WHEEL_ENCODER.name, on_enc, SENSOR_QOS)
    node.create_subscription(Clock, c.CLOCK.name, lambda msg: None, CLOCK_QOS)
    executor = executor()
    executor.add_node(node)
    forever = Future()
    while True:  # in steps, as the nodes' runner spins
        executor.spin_until_future_complete(forever, timeout_sec=1.0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=('sim', 'learner'), required=True)
    parser.add_argument('--rounds', type=int, default=3000)
    parser.add_argument('--joints', type=int, default=2)
    parser.add_argument('--executor', choices=('events', 'single'), default='events')
    args = parser.parse_args(argv)
    rclpy.init(args=[])
    node = rclpy.create_node(f'pingpong_{args.role}')
    executor = (lambda: EventsExecutor()) if args.executor == 'events' \
        else (lambda: SingleThreadedExecutor())
    try:
        (sim if args.role == 'sim' else learner)(node, executor, args)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
