"""A robot driver with four kinds of clock, counting the learner's commands per period.

Independent of the simulator node. Each tick it publishes ``/clock`` (sim-time modes),
``joint_states`` (stamped, the last commanded targets) and ``wheel_encoder`` (one pulse per
tick), in that order, and receives ``forward_position_controller/commands``.

Modes:
  steady    sim time advances one tick every ``--wall-tick`` s, faster than real time
  gated     as steady, but at every period boundary sim time stops until a command arrives
            (as a lockstep simulator such as Gazebo's step-on-command plugins does)
  wall      wall-clock ticks, stamps from the system clock (learner: use_sim_time false)
  lockstep  the project's lockstep protocol: one observation, one tagged command, one period

A realtime learner labels each command ``period:<k>``. A command counts for period k if the
driver's clock is in period k or later when it arrives (earlier would be a command from the
future: ``bad_claims``); arriving after period k + 1 has begun counts as ``late`` too. In
lockstep the period is the observation the tag answers. After ``--periods`` periods from
the first command the driver writes a JSON result (per-period counts: stepped once, twice or
more, missed; bad and late claims) and exits.

Run: python test/clock_driver.py --mode gated --periods 1000 --out result.json
"""
import argparse
import json
import signal
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Int32

NS = 1_000_000_000
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE)


def _stop(*_):
    raise KeyboardInterrupt


class Driver:
    """The driver's state: its clock, the robot's targets and the commands per period."""

    def __init__(self, node, args):
        self.node, self.args = node, args
        self.period_ns = round(args.period * NS)
        self.tick_ns = round(args.tick * NS)
        self.t = 0  # sim time (ns)
        self.count = 0
        self.targets = [0.0] * args.joints
        self.names = [f'joint{j + 1}' for j in range(args.joints)]
        self.per_period = {}  # period -> commands counted for it
        self.bad_claims = 0
        self.late = 0
        self.first = None
        self.pub_clock = node.create_publisher(Clock, '/clock', RELIABLE)
        self.pub_js = node.create_publisher(JointState, 'joint_states', RELIABLE)
        self.pub_enc = node.create_publisher(Int32, 'wheel_encoder', RELIABLE)
        node.create_subscription(Float64MultiArray, 'forward_position_controller/commands',
                                 self.on_command, RELIABLE)
        self.waiting_for = None  # gated / lockstep: the period (or stamp) being waited on
        self.answered = False

    def now(self):
        """Return the driver's clock (ns): sim time, or the system clock in wall mode."""
        return time.time_ns() if self.args.mode == 'wall' else self.t

    def on_command(self, msg):
        self.targets = list(msg.data)
        label = msg.layout.dim[0].label if msg.layout.dim else ''
        current = self.now() // self.period_ns
        if self.args.mode == 'lockstep':
            claim = int(label.split(':', 1)[1]) // self.period_ns \
                if label.startswith('lockstep:') else None
            ok = claim == current
        else:
            claim = int(label.split(':', 1)[1]) if label.startswith('period:') else None
            ok = claim is not None and claim <= current
        if not ok:
            self.bad_claims += 1
            return
        if claim < current - 1:
            self.late += 1
        if self.first is None:
            self.first = claim
        self.per_period[claim] = self.per_period.get(claim, 0) + 1
        if claim == self.waiting_for:
            self.answered = True

    def publish(self, stamp):
        sec, nanosec = divmod(stamp, NS)
        if self.args.mode != 'wall':
            clock = Clock()
            clock.clock.sec, clock.clock.nanosec = sec, nanosec
            self.pub_clock.publish(clock)
        js = JointState(name=self.names, position=self.targets)
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
        self.pub_js.publish(js)
        self.count += 1
        self.pub_enc.publish(Int32(data=self.count))

    def finished(self):
        return self.first is not None and self.now() // self.period_ns > \
            self.first + self.args.periods

    def result(self):
        first = self.first + 1  # the learner may have started inside the first one
        counts = [self.per_period.get(k, 0) for k in range(first, first + self.args.periods)]
        return {'mode': self.args.mode, 'periods': len(counts),
                'once': sum(c == 1 for c in counts), 'twice': sum(c > 1 for c in counts),
                'missed': sum(c == 0 for c in counts), 'bad_claims': self.bad_claims,
                'late': self.late}


def run(driver, executor, args):
    """Tick until the periods are counted (or the wall-clock timeout)."""
    start = time.monotonic()
    deadline = start + args.timeout
    next_tick = start
    stall = None if args.stall_after is None else (start + args.stall_after,
                                                   start + args.stall_after + args.stall)
    while not driver.finished() and time.monotonic() < deadline:
        if args.mode == 'wall':
            if stall is None or not stall[0] <= time.monotonic() < stall[1]:
                driver.publish(time.time_ns())
            next_tick += args.tick
        else:
            driver.publish(driver.t)
            boundary = driver.t % driver.period_ns == 0
            if args.mode == 'lockstep' or (args.mode == 'gated' and boundary):
                # Sim time stands still until the command of this period arrives.
                driver.waiting_for, driver.answered = driver.t // driver.period_ns, False
                wait_end = time.monotonic() + args.gate_timeout
                while not driver.answered and time.monotonic() < wait_end:
                    executor.spin_once(timeout_sec=0.01)
                if not driver.answered and args.mode == 'lockstep':
                    continue  # publish the same observation again
            driver.t += driver.period_ns if args.mode == 'lockstep' else driver.tick_ns
            next_tick += args.wall_tick
        while True:
            left = next_tick - time.monotonic()
            executor.spin_once(timeout_sec=max(left, 0.0))
            if left <= 0:
                break


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--mode', choices=('steady', 'gated', 'wall', 'lockstep'),
                        required=True)
    parser.add_argument('--periods', type=int, default=1000)
    parser.add_argument('--period', type=float, default=0.2, help='control period (s)')
    parser.add_argument('--tick', type=float, default=0.02, help='clock tick (s)')
    parser.add_argument('--wall-tick', type=float, default=0.001,
                        help='sim-time modes: wall s per tick')
    parser.add_argument('--joints', type=int, default=2)
    parser.add_argument('--gate-timeout', type=float, default=2.0)
    parser.add_argument('--timeout', type=float, default=120.0)
    parser.add_argument('--stall-after', type=float, default=None,
                        help='wall mode: stop publishing after this many s ...')
    parser.add_argument('--stall', type=float, default=3.0, help='... for this many s')
    parser.add_argument('--out', required=True)
    args = parser.parse_args()
    rclpy.init(args=[])
    node = rclpy.create_node('clock_driver')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    driver = Driver(node, args)
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)  # also when started with SIGINT ignored
    try:
        while not driver.pub_js.get_subscription_count():
            executor.spin_once(timeout_sec=0.05)
        run(driver, executor, args)
        with open(args.out, 'w') as f:
            json.dump(driver.result() if driver.first is not None else {'error': 'no command'},
                      f)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
