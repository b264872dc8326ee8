"""Tiny rclpy drivers for testing ``btac check-driver``; each ``--fault`` breaks one rule.

A hobby-servo style driver of ``--joints`` (any number, default joint1,joint2): it reports
the last commanded angle as the joint position (start: the middle of the range), publishes
joint_states and wheel_encoder at ``--rate`` and subscribes to
forward_position_controller/commands.

Faults:
  none            conforms to the contract
  wrong-names     joint_states names are shoulder, elbow, ... instead of --joints
  nan             joint_states positions are NaN
  silent-encoder  the wheel_encoder publisher exists but never publishes
  encoder-jump    the encoder count jumps by 100000 pulses every message
  command-qos     the command subscription is TRANSIENT_LOCAL: the learner's VOLATILE
                  publisher never matches it, so the robot would never receive a command

Run: python test/fake_drivers.py --fault nan [--namespace NS] [--joints a,b,c]; ends on
SIGINT/SIGTERM.
"""
import argparse
import math
import signal

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Int32

FAULTS = ('none', 'wrong-names', 'nan', 'silent-encoder', 'encoder-jump', 'command-qos')


def _stop(*_):
    raise KeyboardInterrupt


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--fault', choices=FAULTS, default='none')
    parser.add_argument('--namespace', default='')
    parser.add_argument('--rate', type=float, default=50.0)
    parser.add_argument('--low', type=float, default=-0.8)
    parser.add_argument('--high', type=float, default=0.8)
    parser.add_argument('--joints', default='joint1,joint2')
    args = parser.parse_args()

    rclpy.init(args=[])
    node = rclpy.create_node('fake_driver', namespace=args.namespace)
    joints = args.joints.split(',')
    names = (['shoulder', 'elbow', *(f'wrist{i}' for i in range(len(joints) - 2))]
             [:len(joints)] if args.fault == 'wrong-names' else joints)
    positions = [(args.low + args.high) / 2] * len(joints)
    count = [0]

    def on_command(msg):
        if len(msg.data) == len(joints) and all(args.low <= v <= args.high for v in msg.data):
            positions[:] = list(msg.data)

    command_qos = QoSProfile(depth=10)
    if args.fault == 'command-qos':
        command_qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    node.create_subscription(Float64MultiArray, 'forward_position_controller/commands',
                             on_command, command_qos)
    joint_pub = node.create_publisher(JointState, 'joint_states', qos_profile_sensor_data)
    encoder_pub = node.create_publisher(Int32, 'wheel_encoder', qos_profile_sensor_data)

    def tick():
        msg = JointState()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.name = names
        msg.position = [math.nan] * len(joints) if args.fault == 'nan' else list(positions)
        joint_pub.publish(msg)
        if args.fault == 'silent-encoder':
            return
        count[0] += 100000 if args.fault == 'encoder-jump' else 1
        encoder_pub.publish(Int32(data=count[0] % (1 << 31)))

    node.create_timer(1.0 / args.rate, tick)
    print('ready', flush=True)
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)  # also when started with SIGINT ignored
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
