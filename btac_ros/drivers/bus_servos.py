"""Serial-bus servos: calibrated commands out, measured joint states in, and their health.

The joints of a :class:`ServoDriverConfig` with ``hardware: feetech | dynamixel`` on one
:class:`btac_ros.drivers.bus_client.BusClient`:

* Calibration: an angle is linear in the servo's ticks through (joint_low, ticks_low) and
  (joint_high, ticks_high); ``ticks_high < ticks_low`` is a reversed servo.
* Configure (the constructor): read every present position (a servo that does not answer is
  a StartupError naming its id). Start (:meth:`BusServos.start`): write it back as the goal
  in one sync write, set the torque limit, and only then enable torque: nothing moves before
  the first command.
* :meth:`BusServos.command`: NaN, inf or the wrong length write nothing and are counted;
  targets outside [joint_low, joint_high] are clamped and counted; the goals of every servo
  not in hold go out in one sync write.
* :meth:`BusServos.read`: one sync read of present position, speed and load: the measured
  joint state (rad, rad/s, N m). A servo without a status packet after ``retries`` makes the
  whole read None (no partial or invented state) and is named in :attr:`silent` until it
  answers again. Each period one servo's voltage, temperature and error bits are read in
  turn; a servo over ``max_temperature``, outside [min_voltage, max_voltage] or reporting an
  error bit is put in hold: torque off, its goals no longer written, until the driver
  restarts.
* ``command_timeout`` with ``on_timeout: relax``: torque off until the next command. On
  :meth:`close`: torque off.
"""
import math

from btac_ros.drivers.servo_group import ServoGroup

FAILED_READS = 'failed_reads'
HOLDS = 'holds'


def error_reasons(protocol, bits):
    """Return the names of the error bits ``bits`` of a status or hardware error byte."""
    return [name for bit, name in protocol.errors.items() if bits & bit]


class BusServos(ServoGroup):
    """The joints of ``cfg`` on an open ``bus``, started safely at ``now``."""

    def __init__(self, cfg, bus, now):
        from btac_ros.drivers.hardware import StartupError
        super().__init__(cfg, now, FAILED_READS, HOLDS)
        self.bus = bus
        self.ids = list(cfg.ids)
        self.held = {}      # id -> reason
        self.silent = []    # ids that did not answer the last read
        self._turn = 0
        n = len(cfg.joints)
        self._slope = [(cfg.joint_high[j] - cfg.joint_low[j]) / (cfg.ticks_high[j]
                                                                 - cfg.ticks_low[j])
                       for j in range(n)]
        models = [bus.models[i] for i in self.ids]
        self._speed = [m.speed_unit * m.ticks_per_turn / (2 * math.pi) for m in models]
        self._effort = [m.load_unit * m.stall_torque for m in models]
        present = bus.read_present(self.ids)
        missing = [i for i in self.ids if i not in present]
        if missing:
            raise StartupError('ids', f'servo {", ".join(map(str, missing))} does not answer '
                               f'on {cfg.port} at {cfg.baudrate} baud (btac servos scan)')
        self.goals = {i: present[i][0] for i in self.ids}
        self.state = self._joint_state(present)
        self.angles = list(self.state[0])
        self.relaxed = True  # torque is off until start

    def start(self, now):
        """Goal = the present position (read again), torque limit, then torque on."""
        present = self.bus.read_present(self.ids)
        self.goals.update({i: present[i][0] for i in self.ids if i in present})
        self.bus.write_goals({i: g for i, g in self.goals.items() if i not in self.held})
        self.bus.write_torque_limit(self.ids, self.cfg.torque_limit)
        self.bus.set_torque([i for i in self.ids if i not in self.held], True)
        self.relaxed = self.timed_out = False
        self.last_command = now

    def describe(self):
        """Return the start-up line: the servos, their models and the bus."""
        cfg = self.cfg
        return (f'{len(cfg.joints)} {cfg.hardware} servos {list(cfg.ids)} '
                f'({", ".join(sorted(set(cfg.models)))}) on {cfg.port} at {cfg.baudrate} baud, '
                f'torque on at their present positions; encoder {cfg.encoder}')

    # -- calibration ----------------------------------------------------------------------
    def to_ticks(self, j, angle):
        """Return the ticks of joint j's ``angle`` (rad), rounded."""
        cfg = self.cfg
        return round(cfg.ticks_low[j] + (angle - cfg.joint_low[j]) / self._slope[j])

    def to_angle(self, j, ticks):
        """Return the angle (rad) of joint j at ``ticks``."""
        return self.cfg.joint_low[j] + (ticks - self.cfg.ticks_low[j]) * self._slope[j]

    def _joint_state(self, present):
        positions, velocities, efforts = [], [], []
        for j, i in enumerate(self.ids):
            ticks, speed, load = present[i]
            positions.append(self.to_angle(j, ticks))
            velocities.append(speed * self._speed[j] * self._slope[j])
            # The load's sign follows the servo's direction, as the speed's does.
            efforts.append(load * self._effort[j] * math.copysign(1.0, self._slope[j]))
        return positions, velocities, efforts

    # -- one period -----------------------------------------------------------------------
    def _apply(self, targets):
        goals = {i: self.to_ticks(j, a) for j, (i, a) in enumerate(zip(self.ids, targets))
                 if i not in self.held}
        if goals:
            self.bus.write_goals(goals)
        if self.relaxed:
            self.bus.set_torque([i for i in self.ids if i not in self.held], True)
        self.goals.update(goals)

    def read(self):
        """Return the measured (positions, velocities, efforts), or None if a servo is silent.

        Also checks one servo's health, in turn; returns the ids newly put in hold in
        :attr:`new_holds`.
        """
        present = self.bus.read_present(self.ids)
        self.silent = [i for i in self.ids if i not in present]
        self.new_holds = []
        if self.silent:
            self.counters[FAILED_READS] += 1
            return None
        self.state = self._joint_state(present)
        self.angles = list(self.state[0])
        self._check_health(self.ids[self._turn % len(self.ids)])
        self._turn += 1
        return self.state

    def _check_health(self, servo_id):
        if servo_id in self.held:
            return
        health = self.bus.read_health(servo_id)
        if health is None:
            return
        volts, celsius, bits = health
        cfg = self.cfg
        reasons = error_reasons(cfg.protocol, bits)
        if celsius > cfg.max_temperature:
            reasons.append(f'temperature {celsius:.0f} C > max_temperature '
                           f'{cfg.max_temperature:g}')
        if not cfg.min_voltage <= volts <= cfg.max_voltage:
            reasons.append(f'voltage {volts:.1f} V outside [{cfg.min_voltage:g}, '
                           f'{cfg.max_voltage:g}]')
        if reasons:
            self.bus.set_torque([servo_id], False)
            self.held[servo_id] = ', '.join(reasons)
            self.counters[HOLDS] += 1
            self.new_holds.append(servo_id)

    def relax(self):
        """Torque off on every servo: limp until the next command."""
        self.bus.set_torque(self.ids, False)
        self.relaxed = True

    def close(self):
        """Shutdown: torque off on every servo."""
        self.bus.set_torque(self.ids, False)
        self.relaxed = True
