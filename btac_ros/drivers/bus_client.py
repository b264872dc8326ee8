"""The driver's side of a serial servo bus, through the vendors' own SDKs.

Feetech: ``scservo_sdk`` (``feetech-servo-sdk``, the SDK LeRobot uses); Dynamixel:
``dynamixel_sdk`` (Robotis), protocol 2.0. Both open the port with pyserial, so a
pseudo-terminal (:class:`btac_ros.drivers.fake_bus.FakeBus`) stands in for
``/dev/ttyUSB0``. One bus transaction per direction per period:

* :meth:`BusClient.write_goals`: every goal position in one sync write (0x83);
* :meth:`BusClient.read_present`: present position, speed and load of every servo in one
  sync read (0x82), retried ``retries`` times; the SCS series has no sync read in its
  firmware, so there it is one read per servo (the SDK's readTxRx).

scservo_sdk keeps the byte order in a module global (``PacketHandler(end)``): every servo
on one Feetech bus must share it (all STS, or all SCS).
"""
import importlib
import termios

import serial

SUCCESS = 0  # COMM_SUCCESS of both SDKs
PORT_ERRORS = (serial.SerialException, OSError, termios.error)


class BusClient:
    """One open bus of a vendor's ``protocol`` on ``port``; ``models``: {id: model name}."""

    def __init__(self, protocol, port, baudrate, models, retries=2):
        self.protocol = protocol
        self.models = {i: protocol.models[m] for i, m in models.items()}
        self.retries = retries
        self.failed_reads = 0
        self.port_errors = 0  # reads and writes the serial port itself refused
        sdk = importlib.import_module(protocol.sdk_module)
        self.handler = protocol.packet_handler(sdk, list(self.models.values()))
        self.sdk = sdk
        self.port = sdk.PortHandler(port)
        if not self.port.openPort():
            raise OSError(f'cannot open {port}')
        if not self.port.setBaudRate(baudrate):
            self.port.closePort()
            raise OSError(f'{port}: baud rate {baudrate} not supported')
        self._words = protocol.goal_width

    def close(self):
        """Close the port."""
        self.port.closePort()

    # -- discovery ------------------------------------------------------------------------
    def ping(self, servo_id):
        """Return the model number of ``servo_id``, or None when it does not answer."""
        number, result, _ = self.handler.ping(self.port, servo_id)
        return number if result == SUCCESS else None

    def model_name(self, number):
        """Return the model name of a model number, or 'unknown <n>'."""
        for name, m in self.protocol.models.items():
            if m.number == number:
                return name
        return f'unknown {number}'

    # -- one period -----------------------------------------------------------------------
    def write_goals(self, goals):
        """Write ``goals`` ({id: ticks}) in one sync write; return True when it went out."""
        group = self.sdk.GroupSyncWrite(self.port, self.handler, self._goal_address(),
                                        self._words)
        for servo_id, ticks in goals.items():
            group.addParam(servo_id, list(self._encode(servo_id, int(ticks), self._words)))
        return self._send(group)

    def read_present(self, ids):
        """Return {id: (position ticks, speed, load)} of the servos that answered."""
        out = {}
        todo = list(ids)
        for _ in range(self.retries + 1):
            if not todo:
                break
            try:
                got = self._read_once(todo)
            except PORT_ERRORS:  # the adapter unplugged, the port gone: nothing answered
                self.port_errors += 1
                got = {}
            out.update(got)
            todo = [i for i in todo if i not in got]
        self.failed_reads += bool(todo)
        return out

    def _read_once(self, ids):
        address, length = self.protocol.present_block(self.models[ids[0]])
        raw = {}
        if all(self.protocol.has_sync_read(self.models[i]) for i in ids):
            group = self.sdk.GroupSyncRead(self.port, self.handler, address, length)
            for i in ids:
                group.addParam(i)
            group.txRxPacket()
            for i in ids:
                if group.isAvailable(i, address, length):
                    raw[i] = bytes(group.getData(i, address + k, 1) for k in range(length))
        # SCS servos, and after a failed sync read (both SDKs drop the whole group when one
        # servo is silent): one read per servo, which also names the silent one.
        for i in ids:
            if i not in raw:
                data, result, _ = self.handler.readTxRx(self.port, i, address, length)
                if result == SUCCESS and len(data) == length:
                    raw[i] = bytes(data)
        return {i: self._decode_present(i, data) for i, data in raw.items()}

    def read_health(self, servo_id):
        """Return (voltage V, temperature C, error bits) of one servo, or None."""
        m = self.models[servo_id]
        start = m.present_voltage
        length = m.present_temperature - start + 1
        try:
            data, result, error = self.handler.readTxRx(self.port, servo_id, start, length)
        except PORT_ERRORS:
            self.port_errors += 1
            return None
        if result != SUCCESS or len(data) != length:
            return None
        failed = []

        def read_hardware_error():
            try:
                bits, result, _ = self.handler.read1ByteTxRx(
                    self.port, servo_id, getattr(m, self.protocol.hardware_error))
            except PORT_ERRORS:
                self.port_errors += 1
                failed.append(True)
                return None
            return bits if result == SUCCESS else None

        health = self.protocol.health(data, error, read_hardware_error)
        return None if failed else health

    def write_torque_limit(self, ids, fraction):
        """Write the torque limit (0..1 of the model's range) of ``ids`` (one sync write)."""
        m = self.models[ids[0]]
        group = self.sdk.GroupSyncWrite(self.port, self.handler, m.torque_limit, 2)
        for i in ids:
            value = round(fraction * self.models[i].torque_limit_max)
            group.addParam(i, list(self._encode(i, value, 2)))
        return self._send(group)

    def set_torque(self, ids, on):
        """Switch torque on or off on ``ids`` (one sync write)."""
        address = self.models[ids[0]].torque_enable
        group = self.sdk.GroupSyncWrite(self.port, self.handler, address, 1)
        for i in ids:
            group.addParam(i, [1 if on else 0])
        return self._send(group)

    # -- values ---------------------------------------------------------------------------
    def _send(self, group):
        """Send one sync write; return True when it went out."""
        try:
            return group.txPacket() == SUCCESS
        except PORT_ERRORS:
            self.port_errors += 1
            return False

    def _goal_address(self):
        return next(iter(self.models.values())).goal_position

    def _encode(self, servo_id, value, size):
        return self.protocol.encode(self.models[servo_id], value, size)

    def _decode_present(self, servo_id, data):
        return self.protocol.decode_present(self.models[servo_id], data)
