"""Endpoint checks of ``btac check-driver``: a remote endpoint's type and QoS vs the learner's.

The ROS graph reports each endpoint's QoS as the middleware resolved it; the learner's
profiles are normalised the same way (:func:`as_reported`) before rclpy's
``qos_check_compatible`` compares them.
"""
from rclpy.duration import Duration, Infinite
from rclpy.qos import (DurabilityPolicy, LivelinessPolicy, QoSCompatibility, QoSProfile,
                       ReliabilityPolicy, qos_check_compatible)

from btac_ros.control.driver_checks import Check
from btac_ros.ros.qos import RELIABLE_QOS, SENSOR_QOS


def as_reported(profile):
    """Return ``profile`` with unset policies as the ROS graph reports them.

    The middleware (Fast DDS) reports an unset deadline or lease as infinite, an unset
    liveliness as automatic, unset reliability as reliable and durability as volatile;
    comparing against those values avoids false "deadline" errors.
    """
    reported = QoSProfile(**{name.lstrip('_'): getattr(profile, name.lstrip('_'))
                             for name in QoSProfile.__slots__})
    for name in ('deadline', 'liveliness_lease_duration'):
        if getattr(reported, name) == Duration():
            setattr(reported, name, Infinite)
    if reported.liveliness == LivelinessPolicy.SYSTEM_DEFAULT:
        reported.liveliness = LivelinessPolicy.AUTOMATIC
    if reported.reliability == ReliabilityPolicy.SYSTEM_DEFAULT:
        reported.reliability = ReliabilityPolicy.RELIABLE
    if reported.durability == DurabilityPolicy.SYSTEM_DEFAULT:
        reported.durability = DurabilityPolicy.VOLATILE
    return reported


def learner_sensor_qos():
    """QoS of the learner's joint_states and wheel_encoder subscriptions (sensor data)."""
    return as_reported(SENSOR_QOS)


def learner_command_qos():
    """QoS of the learner's command publisher: reliable, volatile."""
    return as_reported(RELIABLE_QOS)


def _count(n, noun):
    return f'{n} {noun}' + ('' if n == 1 else 's')


def _endpoint_name(info):
    ns = info.node_namespace.rstrip('/')
    return f'{ns}/{info.node_name}' if info.node_name else '(non-ROS endpoint)'


def endpoint_check(name, infos, expected_type, ours_is_publisher, ours, role, hint='',
                   single=False):
    """Type and QoS compatibility of every remote endpoint against the learner's QoS.

    With ``single``, more than one endpoint fails too (a cumulative count needs one source).
    """
    if not infos:
        return Check(name, False, f'no {role}s on the topic' + hint)
    problems, warnings = [], []
    if single and len(infos) > 1:
        problems.append(f'{_count(len(infos), role)} ({", ".join(map(_endpoint_name, infos))}): '
                        'the count must come from one source')
    for info in infos:
        who = _endpoint_name(info)
        if info.topic_type != expected_type:
            problems.append(f'{who} uses type {info.topic_type}, not {expected_type}')
            continue
        pub, sub = (ours, info.qos_profile) if ours_is_publisher else (info.qos_profile, ours)
        compatibility, reason = qos_check_compatible(pub, sub)
        reason = ', '.join(part.split(': ', 1)[-1].strip() for part in reason.split(';')
                           if part.strip())
        if compatibility == QoSCompatibility.ERROR:
            problems.append(f'{who} QoS incompatible with the learner: {reason}')
        elif compatibility == QoSCompatibility.WARNING:
            warnings.append(f'{who}: {reason}')
    if problems:
        return Check(name, False, '; '.join(problems))
    text = f'{_count(len(infos), role)}, type and QoS compatible with the learner'
    return Check(name, True, text + (f' (warning: {"; ".join(warnings)})' if warnings else ''))
