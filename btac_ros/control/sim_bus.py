"""A simulated robot as serial-bus hardware: its servos on a pty bus, its wheel on a second pty.

The simulator node's bus mode (``bus: feetech | dynamixel``). Joint k of the robot is servo id
k + 1 of the vendor's default model (``sts3215`` or ``xl430-w250``), its horn centred: ticks =
(max_ticks + 1) / 2 + angle * ticks_per_turn / (2 pi) (:func:`sim_ticks`). After each stretch of
physics, :meth:`SimBus.sync` takes the goals the driver wrote (a servo with torque off holds
where it is: the simulation has no limp joint) and writes the measured positions and speeds
into the registers; the wheel's count goes out as one line on the counter pty, the
``encoder: serial`` format of ``servo_driver``. ``servo_driver`` then runs exactly as on
hardware, on the pty paths (or the links ``bus_port`` and ``encoder_port`` to them).
"""
import errno
import math
import os
import pathlib
import tty

from btac_ros.drivers.fake_bus import FakeBus, FakeServo
from btac_ros.drivers.vendors import protocol


def sim_ticks(vendor, angles):
    """Return the ticks of ``angles`` (rad) on the simulated servos of ``vendor`` (a name)."""
    p = protocol(vendor)
    m = p.models[p.default_model]
    return [round((m.max_ticks + 1) / 2 + a * m.ticks_per_turn / (2 * math.pi)) for a in angles]


def _link(target, link):
    if link:
        path = pathlib.Path(link)
        path.unlink(missing_ok=True)
        path.symlink_to(target)


class SimBus:
    """Serve ``sim``'s joints on a ``vendor`` bus; ``bus_link``/``encoder_link``: symlinks."""

    def __init__(self, sim, vendor, bus_link='', encoder_link=''):
        self.sim = sim
        self.protocol = protocol(vendor)
        self.model = self.protocol.models[self.protocol.default_model]
        self.low, self.high = sim.joint_limits
        self.ids = list(range(1, sim.n_joints + 1))
        self.servos = {i: FakeServo(self.protocol, self.model.name, i) for i in self.ids}
        self._per_rad = self.model.ticks_per_turn / (2 * math.pi)
        self._centre = (self.model.max_ticks + 1) / 2
        self._goals = None
        self._write_present()
        self.server = FakeBus(self.protocol, self.servos)
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.encoder_path = os.ttyname(self._slave)
        self.links = [link for link in (bus_link, encoder_link) if link]
        _link(self.server.path, bus_link)
        _link(self.encoder_path, encoder_link)

    @property
    def bus_path(self):
        """Return the pty path of the servo bus."""
        return self.server.path

    def describe(self):
        """Return the start-up line: the bus, its servos and their calibration, the counter."""
        low, high = self.calibration()
        return (f'{self.protocol.name} bus on {self.bus_path} (ids {self.ids}, '
                f'{self.model.name}; ticks_low {low}, ticks_high {high}), wheel counter on '
                f'{self.encoder_path}')

    def calibration(self):
        """Return (ticks_low, ticks_high): the ticks at the robot's joint limits."""
        return sim_ticks(self.protocol.name, self.low), sim_ticks(self.protocol.name, self.high)

    def _write_present(self):
        speed_unit = self.model.speed_unit * self._per_rad  # ticks/s per speed unit
        for i, q, v in zip(self.ids, self.sim.joint_positions(), self.sim.joint_velocities()):
            self.servos[i].set_present(round(self._centre + q * self._per_rad),
                                       round(v * self._per_rad / speed_unit))

    def sync(self):
        """Take the goals written since the last call; publish present state and the count."""
        with self.server.lock:
            goals = tuple(self.servos[i].goal if self.servos[i].torque else None
                          for i in self.ids)
            if goals != self._goals:
                self._goals = goals
                present = self.sim.joint_positions()
                targets = [present[k] if g is None else (g - self._centre) / self._per_rad
                           for k, g in enumerate(goals)]
                self.sim.set_targets([min(max(t, lo), hi) for t, lo, hi
                                      in zip(targets, self.low, self.high)])
            self._write_present()
        try:
            os.write(self._master, f'{self.sim.encoder_count()}\n'.encode())
        except OSError as exc:  # nobody reads the counter: the pty's buffer is full
            if exc.errno != errno.EAGAIN:
                raise

    def close(self):
        """Stop the bus, close the counter pty, remove the links."""
        self.server.close()
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        for link in self.links:
            pathlib.Path(link).unlink(missing_ok=True)
