"""A serial servo bus on a pseudo-terminal: Feetech or Dynamixel 2.0, byte for byte.

:class:`FakeBus` opens a pty (``os.openpty``); a driver opens :attr:`FakeBus.path` as it
would open ``/dev/ttyUSB0``. A thread answers every instruction as the servos on a real bus
do: ping, read, write, sync read (one status per servo, in order), sync write (no answer),
with the vendor's checksum (Feetech) or CRC-16 and byte stuffing (Dynamixel), the status
error bits and the servo's return delay. A packet with a bad checksum gets no answer, as on
hardware.

Each :class:`FakeServo` is a register file. Whatever backs the joints (a PyBullet robot, or
``ideal=True``: every servo at its goal at once) reads its goal and torque switch and writes
its present position, speed, load, voltage and temperature, under :attr:`FakeBus.lock`.

Faults, on request: ``silent`` (a servo that never answers), ``drop`` (the next n answers
lost), ``corrupt`` (the next n answers with a wrong checksum), and a servo's temperature,
voltage or hardware error bits set through its registers.
"""
import os
import select
import threading
import time
import tty



class FakeServo:
    """One servo's register file on a bus of a vendor's ``protocol``; ``model``: its name."""

    def __init__(self, protocol, model, servo_id):
        self.protocol = protocol
        self.model = protocol.models[model]
        self.id = servo_id
        self.registers = bytearray(256)
        self.write_value(self.model.model_number, self.model.number, 2)
        self.voltage = protocol.fake_voltage
        self.temperature = 30.0
        self._error = 0
        self.writes = 0  # instructions that wrote to this servo
        self.moves = []  # present positions (ticks) a hand moves it to, one per present read

    # -- values in the vendor's encoding --------------------------------------------------
    def read_value(self, address, size):
        data = self.registers[address:address + size]
        return int.from_bytes(data, self.protocol.byteorder(self.model))

    def write_value(self, address, value, size):
        self.registers[address:address + size] = (value % (1 << 8 * size)).to_bytes(
            size, self.protocol.byteorder(self.model))

    @property
    def torque(self):
        """Return True when torque is enabled."""
        return bool(self.registers[self.model.torque_enable])

    @property
    def goal(self):
        """Return the goal position in ticks."""
        return self.read_value(self.model.goal_position, self.protocol.goal_width)

    def set_present(self, ticks, speed=0, load=0):
        """Set present position (ticks), speed and load (the vendor's units, signed)."""
        for address, value, size in self.protocol.present_registers(self.model, ticks, speed,
                                                                    load):
            self.write_value(address, value, size)

    def follow(self):
        """Act as an ideal servo: present position = goal while torque is on."""
        if self.torque:
            self.set_present(self.goal)

    @property
    def voltage(self):
        return self.read_value(self.model.present_voltage, self.protocol.voltage_width) / 10.0

    @voltage.setter
    def voltage(self, volts):
        self.write_value(self.model.present_voltage, int(round(volts * 10)),
                         self.protocol.voltage_width)

    @property
    def temperature(self):
        return float(self.registers[self.model.present_temperature])

    @temperature.setter
    def temperature(self, celsius):
        self.registers[self.model.present_temperature] = int(round(celsius))

    @property
    def error(self):
        """Return the hardware error bits this servo reports (set them to inject a fault)."""
        register = self.protocol.hardware_error
        return self.registers[getattr(self.model, register)] if register else self._error

    @error.setter
    def error(self, bits):
        register = self.protocol.hardware_error
        if register:
            self.registers[getattr(self.model, register)] = bits
        else:
            self._error = bits

    def status_error(self):
        """Return the error byte of this servo's status packets."""
        return self.protocol.status_error(self.error)


class FakeBus:
    """Serve ``servos`` ({id: FakeServo}) of one vendor's ``protocol`` on a pty until closed."""

    def __init__(self, protocol, servos, return_delay_us=0.0, ideal=False):
        self.protocol = protocol
        self.servos = dict(servos)
        self.return_delay = return_delay_us * 1e-6
        self.ideal = ideal  # every servo at its goal as soon as it is written (torque on)
        self.lock = threading.Lock()
        self.silent = set()
        self.drop = 0
        self.corrupt = 0
        self.packets = {}  # instruction code -> count
        self.bad_packets = 0
        self.rx_bytes = self.tx_bytes = 0
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.path = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name=f'{protocol.name}-bus',
                                        daemon=True)
        self._thread.start()

    def close(self):
        """Stop answering and close the pty (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(2.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        self._master = self._slave = -1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the answering thread ---------------------------------------------------------------
    def _serve(self):
        buffer = bytearray()
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                chunk = os.read(self._master, 4096)
            except OSError:
                return
            self.rx_bytes += len(chunk)
            buffer += chunk
            while True:
                found, used = self.protocol.parse(buffer)
                del buffer[:used]
                if found is None:
                    break
                servo_id, code, params, ok = found
                if not ok:
                    self.bad_packets += 1
                    continue
                with self.lock:
                    self.packets[code] = self.packets.get(code, 0) + 1
                    replies = self._handle(servo_id, code, bytes(params))
                    if self.ideal:
                        for servo in self.servos.values():
                            servo.follow()
                for reply in replies:
                    self._send(reply)

    def _send(self, reply):
        if self.drop:
            self.drop -= 1
            return
        if self.corrupt:
            self.corrupt -= 1
            reply = reply[:-1] + bytes([reply[-1] ^ 0x5A])
        if self.return_delay:
            time.sleep(self.return_delay)
        self.tx_bytes += len(reply)
        os.write(self._master, reply)

    def _status(self, servo, params=b''):
        return self.protocol.status(servo.id, servo.status_error(), params)

    def _live(self, servo_id):
        servo = self.servos.get(servo_id)
        return None if servo is None or servo_id in self.silent else servo

    def _read(self, servo, address, length):
        """Return the status packet of a read; a read of the position takes the next move."""
        position = self.protocol.position_address(servo.model)
        if servo.moves and address <= position < address + length:
            servo.set_present(servo.moves.pop(0))
        return self._status(servo, bytes(servo.registers[address:address + length]))

    def _address_length(self, params):
        """Return (address, length, the rest) of a read or sync packet's parameters."""
        width = self.protocol.address_width
        if len(params) < 2 * width:
            return 0, 0, b''
        address = int.from_bytes(params[:width], 'little')
        return address, int.from_bytes(params[width:2 * width], 'little'), params[2 * width:]

    def _handle(self, servo_id, code, params):
        """Return the status packets that answer one instruction."""
        p = self.protocol
        addr_len = self._address_length
        if code == p.PING:
            servo = self._live(servo_id)
            if servo is None:
                return []
            return [self._status(servo, p.ping_params(servo.model))]
        if code == p.READ:
            servo = self._live(servo_id)
            address, length, _ = addr_len(params)
            if servo is None or length == 0:
                return []
            return [self._read(servo, address, length)]
        if code == p.WRITE:
            width = p.address_width
            address = int.from_bytes(params[:width], 'little')
            data = params[width:]
            targets = self.servos.values() if servo_id == p.BROADCAST else \
                [s for s in (self._live(servo_id),) if s is not None]
            for servo in targets:
                servo.registers[address:address + len(data)] = data
                servo.writes += 1
            if servo_id == p.BROADCAST or not targets:
                return []
            return [self._status(targets[0])]
        if code == p.SYNC_WRITE:
            address, length, rest = addr_len(params)
            for k in range(0, len(rest) - length, length + 1):
                servo = self._live(rest[k])
                if servo is not None:
                    servo.registers[address:address + length] = rest[k + 1:k + 1 + length]
                    servo.writes += 1
            return []
        if code == p.SYNC_READ:
            if not all(p.has_sync_read(s.model) for s in self.servos.values()):
                return []  # SCS firmware: no sync read
            address, length, ids = addr_len(params)
            return [self._read(s, address, length)
                    for s in (self._live(i) for i in ids) if s is not None]
        return []
