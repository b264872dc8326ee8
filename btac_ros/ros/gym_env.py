"""``RosRobotEnv``: any Gymnasium agent on the robot contract, simulated or real.

The env is a ROS node of its own (its own rclpy context and executor, spun inside
``reset`` and ``step``) that speaks the driver contract exactly as the learner node does:
``joint_states`` and ``wheel_encoder`` with the learner's sensor QoS, commands on
``forward_position_controller/commands`` (reliable), names and QoS from
:mod:`btac_ros.control.contract`, messages checked by :mod:`btac_ros.control.inputs`, the
lockstep protocol of :mod:`btac_ros.control.lockstep`, the counter arithmetic of
:mod:`btac_ros.control.encoder`, and at start the endpoint checks of ``btac check-driver``
(:func:`btac_ros.ros.qos_checks.endpoint_check`).

==================  =====================================================================
Observation         as :class:`btac_ros.robots.envs.CrawlerEnv`: ``obs='index'``
                    MultiDiscrete([P] * N), the commanded joint indices (realtime: the
                    measured angles' nearest indices); ``obs='angle'`` Box, rad
Action              ``action='discrete'`` Discrete(P ** N), row-major; ``'multi'``
                    MultiDiscrete([P] * N)
Reward              the wheel pulses of the step (32-bit counter differences), clipped to
                    [-128, 127] (sec. 5)
Dynamics            whatever is behind the topics: the simulator node, or a real driver
Start               ``mode='lockstep'``: the simulator's ``~/reset`` at the start indices
                    drawn from ``np_random`` (as CrawlerEnv draws them), so the same seed and
                    actions give CrawlerEnv's rewards exactly; ``mode='realtime'``: no
                    physical reset, the robot is where it is (an episode is one life)
Episode end         never terminated; truncated after ``max_episode_steps``, or early with
                    ``info['stale'] = True`` when no observation answers within ``timeout`` s
Info                ``pulses``, ``encoder_count``, ``stamp_ns``, ``joint_positions``
                    (measured), ``stale``, ``resent`` (lockstep re-sends of the command)
==================  =====================================================================

Every wait has a timeout: a missing simulator or driver raises TimeoutError at start or
reset naming what was not seen; a driver that stalls mid-episode ends it with
``truncated=True`` and ``info['stale']``.
"""
import array
import os
import pathlib
import sys
import tempfile
import time
from typing import Any, Optional, Sequence, Tuple
import weakref

import gymnasium as gym
import numpy as np

from btac_ros.control import contract as c, inputs
from btac_ros.control.encoder import wrap_difference
from btac_ros.control.lockstep import make_tag, ObservationPairer, split_wheel_count, \
    stamp_ns
from btac_ros.control.processes import start as start_process, stop as stop_process
from btac_ros.core.reward import clip_reward
from btac_ros.robots.spaces import check_modes, JointSpaces
from btac_ros.ros import service_call

MODES = c.MODES
SPIN = 0.005  # s per executor spin while waiting


class RosRobotEnv(gym.Env):
    """A Gymnasium env over the ROS 2 robot contract (module docstring)."""

    metadata: dict = {'render_modes': []}

    def __init__(self, robot: Any = 'a', *, joints: Optional[Sequence[str]] = None,
                 low: Optional[Sequence[float]] = None, high: Optional[Sequence[float]] = None,
                 positions: int = 8, namespace: str = '', mode: str = 'lockstep',
                 action: str = 'discrete', obs: str = 'index', launch_simulator: bool = True,
                 seed: int = 0, max_episode_steps: int = 3000, control_period: float = 0.2,
                 timeout: float = 10.0, start_timeout: float = 30.0,
                 resend_timeout: float = 0.25, log_dir: Any = None) -> None:
        if mode not in MODES:
            raise ValueError(f'mode must be one of {MODES}, got {mode!r}')
        check_modes(obs, action)
        if launch_simulator and mode == 'realtime':
            raise ValueError('launch_simulator needs mode=lockstep (a realtime env talks to '
                             'a driver that runs on its own)')
        self.robot, self.mode, self.obs_mode, self.action_mode = robot, mode, obs, action
        if joints is None:
            from btac_ros.robots.models import model, spec
            values = model(robot).learner_values()
            self.robot = spec(robot)  # the simulator node takes a robot file's absolute path
            joints, low, high, positions = (values['joints'], values['joint_low'],
                                            values['joint_high'], values['positions'])
        else:
            self.robot = None
        self.joints = tuple(joints)
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.n_joints, self.n_positions = len(self.joints), int(positions)
        if self.low.shape != (self.n_joints,) or self.high.shape != (self.n_joints,):
            raise ValueError(f'low and high need one angle per joint ({self.n_joints})')
        self._angles = np.linspace(self.low, self.high, self.n_positions, axis=1)
        self.spaces = JointSpaces(self.n_joints, self.n_positions, self.low, self.high, obs,
                                  action)
        self._shape = self.spaces.shape
        k = self.n_joints
        self.observation_space = self.spaces.observation_space
        self.action_space = self.spaces.action_space
        self.max_episode_steps = int(max_episode_steps)
        self.control_period, self.timeout = float(control_period), float(timeout)
        self.start_timeout = float(start_timeout)
        self.resend_timeout = float(resend_timeout)
        self.namespace = namespace.strip('/')
        self._proc: Any = None
        self._stopper: Optional[weakref.finalize] = None
        self._closed = False
        self._index: np.ndarray = np.zeros(k, dtype=np.int64)
        self._t = self._count = self._stamp = 0
        # realtime: (stamp, angles, wall s) of the newest joint state
        self._latest: Optional[Tuple[int, np.ndarray, float]] = None
        self._encoder: Optional[int] = None  # the newest wheel_encoder count
        self._resent = [0]  # lockstep re-sends of the last step's command
        self._next = 0.0  # realtime: monotonic time of the next period boundary
        self.log_path = None
        self._ros_init()
        if launch_simulator:
            self._launch(seed, log_dir)
        try:
            self._wait_for_robot()
        except BaseException:
            self.close()
            raise

    # -- ROS ------------------------------------------------------------------------------
    def _ros_init(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rcl_interfaces.srv import SetParameters
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, Int32, MultiArrayDimension
        from std_srvs.srv import Trigger
        from btac_ros.ros.qos import topic_qos
        self._context = rclpy.Context()
        rclpy.init(args=[], context=self._context)
        self.node = rclpy.create_node('gym_env', namespace='/' + self.namespace,
                                      context=self._context, enable_rosout=False,
                                      start_parameter_services=False)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._pairer = ObservationPairer()
        self.sub_js = self.node.create_subscription(JointState, c.JOINT_STATES.name,
                                                    self._on_joint_state,
                                                    topic_qos(c.JOINT_STATES))
        self.sub_enc = self.node.create_subscription(Int32, c.WHEEL_ENCODER.name,
                                                     self._on_encoder,
                                                     topic_qos(c.WHEEL_ENCODER))
        self.pub_cmd = self.node.create_publisher(Float64MultiArray, c.COMMANDS.name,
                                                  topic_qos(c.COMMANDS))
        self._cmd = Float64MultiArray()
        self._cmd.layout.dim = [MultiArrayDimension(label='', size=self.n_joints,
                                                    stride=self.n_joints)]
        sim = c.SIMULATOR_NODE
        self._reset_client = self.node.create_client(Trigger, c.RESET.on(sim))
        self._param_client = self.node.create_client(SetParameters, c.SET_PARAMETERS.on(sim))
        self.bad_messages = {}

    def _launch(self, seed, log_dir):
        """Start a simulator node (this robot, lockstep, ``seed``) in the env's namespace."""
        log_dir = pathlib.Path(log_dir or tempfile.mkdtemp(prefix='btac_gym_'))
        log_dir.mkdir(parents=True, exist_ok=True)
        suffix = f'_{self.namespace}' if self.namespace else ''
        self.log_path = log_dir / f'simulator{suffix}.log'
        argv = [sys.executable, '-m', 'btac_ros.ros.simulator_node', '--ros-args',
                '-r', f'__ns:=/{self.namespace}', '-p', f'robot:={self.robot}',
                '-p', 'mode:=lockstep', '-p', f'seed:={int(seed or 0)}']
        env = dict(os.environ)
        env.setdefault('ROS_LOG_DIR', str(log_dir / 'ros_log'))
        self._proc = start_process(argv, env, self.log_path)
        # Stopped with the env, or at the latest when this process exits (the simulator runs
        # in a session of its own, so it would outlive a script that never calls close).
        self._stopper = weakref.finalize(self, stop_process, self._proc)

    def _spin_until(self, cond, timeout):
        deadline = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > deadline:
                return False
            if self._proc is not None and self._proc.poll() is not None:
                raise RuntimeError(f'the simulator exited with code {self._proc.returncode} '
                                   f'(see {self.log_path})')
            self._executor.spin_once(timeout_sec=SPIN)
        return True

    def _wait_for_robot(self):
        """Wait for the robot's endpoints; check their types and QoS as check-driver does."""
        from btac_ros.ros.qos_checks import endpoint_check, learner_command_qos, \
            learner_sensor_qos
        node = self.node
        topics = {t: node.resolve_topic_name(t.name) for t in (c.JOINT_STATES, c.COMMANDS)}
        seen = self._spin_until(lambda: self.pub_cmd.get_subscription_count()
                                and self.sub_js.get_publisher_count(), self.start_timeout)
        if not seen:
            raise TimeoutError(f'no robot within {self.start_timeout:g} s: nothing publishes '
                               f'{topics[c.JOINT_STATES]} and subscribes '
                               f'{topics[c.COMMANDS]} in ROS_DOMAIN_ID '
                               f'{os.environ.get("ROS_DOMAIN_ID", "0")}')
        checks = [
            endpoint_check('joint_states publishers',
                           node.get_publishers_info_by_topic(topics[c.JOINT_STATES]),
                           c.JOINT_STATES.type, False, learner_sensor_qos(), 'publisher'),
            endpoint_check('commands subscribers',
                           node.get_subscriptions_info_by_topic(topics[c.COMMANDS]),
                           c.COMMANDS.type, True, learner_command_qos(), 'subscriber')]
        failed = [f'{ch.name}: {ch.reason}' for ch in checks if ch.ok is False]
        if failed:
            raise RuntimeError('the robot does not keep the contract: ' + '; '.join(failed))

    def _on_joint_state(self, msg):
        names, positions, count = split_wheel_count(msg.name, msg.position) \
            if self.mode == 'lockstep' else (msg.name, msg.position, None)
        angles, problem = inputs.joint_angles(names, positions, self.joints, self.low,
                                              self.high, 0.2)
        if problem not in (None, inputs.UNKNOWN_JOINTS):
            self.bad_messages[problem] = self.bad_messages.get(problem, 0) + 1
            return
        stamp = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        if self.mode == 'lockstep':
            self._pairer.on_joint_state(stamp, angles, count)
        else:
            self._latest = (stamp, angles, time.monotonic())

    def _on_encoder(self, msg):
        self._encoder = int(msg.data)
        if self.mode == 'lockstep':
            self._pairer.on_encoder(int(msg.data))

    def _send(self, angles, label):
        self._cmd.data = array.array('d', angles.tolist())
        self._cmd.layout.dim[0].label = label
        self.pub_cmd.publish(self._cmd)

    def _call(self, client, request, what):
        if not self._spin_until(client.service_is_ready, self.timeout):
            raise TimeoutError(f'no {what} service within {self.timeout:g} s '
                               f'({client.srv_name})')
        result = service_call.call(client, request, self._spin_until, self.timeout)
        if result is None:
            raise TimeoutError(f'{what}: no answer within {self.timeout:g} s')
        return result

    # -- actions and observations ---------------------------------------------------------
    def decode_action(self, action: Any) -> np.ndarray:
        """Return the joint indices (int64[N]) of ``action``; ValueError if it is not one."""
        return self.spaces.decode(action)

    def _observe(self, index):
        if self.obs_mode == 'angle':
            return self._angles[np.arange(self.n_joints), index].copy()
        return index.copy()

    def _nearest(self, angles):
        step = (self.high - self.low) / (self.n_positions - 1)
        return np.clip(np.rint((np.asarray(angles) - self.low) / step), 0,
                       self.n_positions - 1).astype(np.int64)

    def _info(self, pulses, angles, stale=False, resent=0):
        return {'pulses': pulses, 'encoder_count': self._count, 'stamp_ns': self._stamp,
                'joint_positions': np.asarray(angles, dtype=np.float64), 'stale': stale,
                'resent': resent}

    # -- the Gymnasium API -----------------------------------------------------------------
    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict] = None) -> Tuple[np.ndarray, dict]:
        """Start an episode (lockstep: the simulator's reset; realtime: fresh sensors)."""
        super().reset(seed=seed)
        start = self.np_random.integers(0, self.n_positions, size=self.n_joints)
        if options and options.get('start_index') is not None:
            start = np.asarray(options['start_index'], dtype=np.int64)
        self._t = 0
        if self.mode == 'realtime':
            return self._reset_realtime()
        from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
        from rcl_interfaces.srv import SetParameters
        from std_srvs.srv import Trigger
        value = ParameterValue(type=ParameterType.PARAMETER_INTEGER_ARRAY,
                               integer_array_value=[int(i) for i in start])
        result = self._call(self._param_client, SetParameters.Request(
            parameters=[Parameter(name='start_index', value=value)]), 'set_parameters')
        if not result.results[0].successful:
            raise ValueError(f'the simulator refused start_index {list(start)}: '
                             f'{result.results[0].reason}')
        self._pairer = ObservationPairer()
        self._call(self._reset_client, Trigger.Request(), 'reset')
        # The observation of the reset: stamp 0, count 0. A re-publication from before the
        # reset can only match it if the robot was not stepped since its last reset: then
        # it differs in the measured angles of the info alone, never in stamp or count.
        obs = self._wait_observation(lambda o: o[0] == 0 and o[2] == 0)
        if obs is None:
            raise TimeoutError(f'no observation after the reset within {self.timeout:g} s')
        self._stamp, angles, self._count, _ = obs
        self._index = start.astype(np.int64)
        return self._observe(self._index), self._info(0, angles)

    def _wait_observation(self, accept=lambda obs: True, resend=None):
        """Spin until the pairer completes an accepted observation; None after the timeout."""
        found = []
        resent = [0]
        last_send = [time.monotonic()]

        def done():
            obs = self._pairer.pop()
            if obs is not None and accept(obs):
                found.append(obs)
                return True
            if resend is not None and time.monotonic() - last_send[0] > self.resend_timeout:
                resend()  # the lockstep re-send: the tag makes it idempotent
                resent[0] += 1
                last_send[0] = time.monotonic()
            return False
        self._resent = resent
        return found[0] if self._spin_until(done, self.timeout) else None

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, dict]:
        """Command ``action`` for one control period; reward = clipped wheel pulses."""
        index = self.decode_action(action)
        angles = self._angles[np.arange(self.n_joints), index]
        if self.mode == 'realtime':
            return self._step_realtime(index, angles)
        label = make_tag(self._stamp)
        self._send(angles, label)
        obs = self._wait_observation(lambda o: o[0] > self._stamp,
                                     resend=lambda: self._send(angles, label))
        self._t += 1
        if obs is None:
            return (self._observe(self._index), 0.0, False, True,
                    self._info(0, np.full(self.n_joints, np.nan), stale=True,
                               resent=self._resent[0]))
        self._stamp, measured, count, _ = obs
        pulses = wrap_difference(count, self._count, c.WHEEL_ENCODER_BITS)
        self._count = count
        self._index = index
        truncated = self._t >= self.max_episode_steps
        return (self._observe(index), float(clip_reward(pulses)), False, truncated,
                self._info(pulses, measured, resent=self._resent[0]))

    # -- realtime ---------------------------------------------------------------------------
    def _fresh(self, since):
        return self._latest is not None and self._latest[2] > since and \
            self._encoder is not None

    def _reset_realtime(self):
        now = time.monotonic()
        if not self._spin_until(lambda: self._fresh(now), self.timeout):
            raise TimeoutError(f'no fresh joint_states and wheel_encoder within '
                               f'{self.timeout:g} s')
        assert self._latest is not None and self._encoder is not None  # fresh, just checked
        self._stamp, angles, _ = self._latest
        self._count = self._encoder
        self._index = self._nearest(angles)
        self._next = time.monotonic() + self.control_period
        return self._observe(self._index), self._info(0, angles)

    def _step_realtime(self, index, angles):
        self._send(angles, '')
        self._spin_until(lambda: time.monotonic() >= self._next, self.control_period * 2)
        self._next = max(self._next + self.control_period, time.monotonic())
        self._t += 1
        stale = self._latest is None or time.monotonic() - self._latest[2] > self.timeout
        if stale:
            return (self._observe(self._index), 0.0, False, True,
                    self._info(0, np.full(self.n_joints, np.nan), stale=True))
        assert self._latest is not None and self._encoder is not None  # not stale
        self._stamp, measured, _ = self._latest
        pulses = wrap_difference(self._encoder, self._count, c.WHEEL_ENCODER_BITS)
        self._count = self._encoder
        self._index = self._nearest(measured)
        truncated = self._t >= self.max_episode_steps
        return (self._observe(self._index), float(clip_reward(pulses)), False, truncated,
                self._info(pulses, measured))

    def close(self) -> None:
        """Stop the simulator this env started; shut its ROS context down."""
        if self._closed:
            return
        self._closed = True
        if self._stopper is not None:
            self._stopper()
        self._executor.shutdown()
        self.node.destroy_node()
        self._context.try_shutdown()


def make_vector(n: int, robot: Any = 'a', **kwargs: Any) -> gym.vector.SyncVectorEnv:
    """Return a gymnasium VectorEnv of ``n`` RosRobotEnv, in namespaces robot0..robot<n-1>.

    Each launches and owns its simulator (``seed`` + i) unless ``launch_simulator=False``,
    when it talks to the driver already running in its namespace.
    """
    seed = kwargs.pop('seed', 0)

    def maker(i):
        return lambda: RosRobotEnv(robot, namespace=f'robot{i}', seed=seed + i, **kwargs)
    return gym.vector.SyncVectorEnv([maker(i) for i in range(n)])
