"""Dynamixel X servos, protocol 2.0: packets, CRC-16, byte stuffing, the X-series table.

::

    instruction  FF FF FD 00  id  len_l len_h  instruction  parameters...  crc_l crc_h
    status       FF FF FD 00  id  len_l len_h  0x55  error  parameters...  crc_l crc_h

``len`` = bytes after it (instruction, parameters, CRC) after byte stuffing: inside the
instruction and parameters each FF FF FD gets an extra FD. The CRC is CRC-16/BUYPASS
(polynomial 0x8005, initial 0, not reflected) over every byte before it. Values are
little-endian. Sync write (0x83): ``address (2), L (2), then (id, L bytes) per servo``;
sync read (0x82): ``address (2), L (2), ids...``, each servo answers its status in id order.
Status error bit 7 (alert) says Hardware Error Status (address 70) is non-zero.
"""
from dataclasses import dataclass

HEADER = b'\xff\xff\xfd\x00'
BROADCAST = 0xFE
STATUS = 0x55
PING, READ, WRITE, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x82, 0x83
ALERT = 0x80
# Hardware Error Status bits (address 70).
HW_VOLTAGE, HW_OVERHEAT, HW_ENCODER, HW_SHOCK, HW_OVERLOAD = 1, 4, 8, 16, 32
HW_ERRORS = {HW_VOLTAGE: 'voltage', HW_OVERHEAT: 'overheat', HW_ENCODER: 'encoder',
             HW_SHOCK: 'electrical shock', HW_OVERLOAD: 'overload'}


@dataclass(frozen=True)
class Model:
    """One X-series model: number, resolution, units and the addresses the driver uses."""

    name: str
    number: int
    load_unit: float        # fraction of the stall torque per unit of Present Load/Current
    stall_torque: float     # N m
    ticks_per_turn: float = 4096.0
    max_ticks: int = 4095
    speed_unit: float = 0.229 * 2 * 3.141592653589793 / 60  # rad/s per unit (0.229 rpm)
    model_number: int = 0
    return_delay: int = 9
    torque_enable: int = 64
    hardware_error: int = 70
    goal_position: int = 116
    present_load: int = 126      # then velocity (128, 4) and position (132, 4): 10 bytes
    present_voltage: int = 144   # 0.1 V, 2 bytes
    present_temperature: int = 146
    torque_limit: int = 36       # PWM Limit, 2 bytes, 0..torque_limit_max (torque off only)
    torque_limit_max: int = 885


MODELS = {
    # XL330-M288-T: Present Current in mA; stall current about 1.47 A.
    'xl330-m288': Model('xl330-m288', 1200, 1.0 / 1470, 0.52),
    # XL430-W250-T: Present Load in 0.1 % of the maximum torque.
    'xl430-w250': Model('xl430-w250', 1060, 0.001, 1.5),
}


def crc16(data):
    """Return the protocol 2.0 CRC of ``data`` (CRC-16/BUYPASS)."""
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = (crc << 1) ^ 0x8005 if crc & 0x8000 else crc << 1
        crc &= 0xFFFF
    return crc


def stuff(data):
    """Return ``data`` with an FD added after every FF FF FD."""
    out = bytearray()
    for byte in data:
        out.append(byte)
        if out[-3:] == b'\xff\xff\xfd':
            out.append(0xFD)
    return bytes(out)


def unstuff(data):
    """Return ``data`` with the stuffed FD after every FF FF FD removed."""
    out = bytearray()
    i = 0
    while i < len(data):
        out.append(data[i])
        if out[-3:] == b'\xff\xff\xfd' and i + 1 < len(data) and data[i + 1] == 0xFD:
            i += 1
        i += 1
    return bytes(out)


def packet(servo_id, instruction, params=b'', error=None):
    """Return an instruction packet, or with ``error`` a status packet (instruction 0x55)."""
    payload = bytes([instruction]) + (bytes([error]) if error is not None else b'') + \
        bytes(params)
    payload = stuff(payload)
    length = len(payload) + 2
    head = HEADER + bytes([servo_id, length & 0xFF, length >> 8]) + payload
    crc = crc16(head)
    return head + bytes([crc & 0xFF, crc >> 8])


def status(servo_id, error, params=b''):
    """Return a status packet."""
    return packet(servo_id, STATUS, params, error)


def sync_write(address, length, items):
    """Return the Sync Write packet of ``items`` [(id, data bytes of ``length``)]."""
    params = bytearray(address.to_bytes(2, 'little') + length.to_bytes(2, 'little'))
    for servo_id, data in items:
        params.append(servo_id)
        params += data
    return packet(BROADCAST, SYNC_WRITE, params)


def sync_read(address, length, ids):
    """Return the Sync Read packet of ``ids``."""
    return packet(BROADCAST, SYNC_READ, address.to_bytes(2, 'little')
                  + length.to_bytes(2, 'little') + bytes(ids))


def parse(buffer):
    """Return (packet or None, bytes consumed) from the start of ``buffer``.

    A packet is (id, instruction, params, ok); for a status packet the instruction is 0x55
    and ``params`` starts with the error byte. ``ok`` is False for a wrong CRC.
    """
    start = buffer.find(HEADER)
    if start < 0:
        return None, max(0, len(buffer) - 3)
    if len(buffer) < start + 7:
        return None, start
    length = buffer[start + 5] | buffer[start + 6] << 8
    end = start + 7 + length
    if length < 3:
        return None, start + 4
    if len(buffer) < end:
        return None, start
    raw = bytes(buffer[start:end])
    ok = crc16(raw[:-2]) == (raw[-2] | raw[-1] << 8)
    payload = unstuff(raw[7:-2])
    return (raw[4], payload[0], payload[1:], ok), end


class Dynamixel:
    """Everything the driver, the fake bus and the config need to know of a Dynamixel bus.

    Protocol 2.0, X series, through Robotis' ``dynamixel_sdk``; found by name in
    :mod:`btac_ros.drivers.vendors`.
    """

    name = 'dynamixel'
    sdk_module = 'dynamixel_sdk'
    default_baud = 57600
    default_model = 'xl430-w250'
    max_id = 252
    models = MODELS
    errors = HW_ERRORS              # Hardware Error Status bits -> names
    address_width = 2
    goal_width = 4
    voltage_width = 2
    fake_voltage = 5.0              # a fake servo's supply (V): the XL330's
    PING, READ, WRITE, SYNC_READ, SYNC_WRITE, BROADCAST = (PING, READ, WRITE, SYNC_READ,
                                                           SYNC_WRITE, BROADCAST)
    parse = staticmethod(parse)

    def packet_handler(self, sdk, models):
        """Return the SDK's packet handler (protocol 2.0)."""
        return sdk.PacketHandler(2.0)

    def check_models(self, models):
        """Return why ``models`` cannot share one bus, or None (X servos always can)."""
        return None

    def byteorder(self, model):
        """Return the byte order of the model's values (always little-endian)."""
        return 'little'

    def present_block(self, model):
        """Return (address, length) of present load, velocity and position, read at once."""
        return model.present_load, 10

    def position_address(self, model):
        """Return the address of the present position (after load and velocity)."""
        return model.present_load + 6

    def has_sync_read(self, model):
        """Return True: every X servo answers Sync Read."""
        return True

    def encode(self, model, value, size):
        """Return the ``size`` little-endian bytes of ``value``."""
        return (value % (1 << 8 * size)).to_bytes(size, 'little')

    def decode_present(self, model, data):
        """Return (position ticks, speed, load) of a present block read."""
        load = int.from_bytes(data[0:2], 'little', signed=True)
        speed = int.from_bytes(data[2:6], 'little', signed=True)
        return int.from_bytes(data[6:10], 'little', signed=True), speed, load

    def present_registers(self, model, ticks, speed, load):
        """Return [(address, value, size)] that set a servo's present position, speed, load."""
        p = model.present_load
        return [(p + 6, int(ticks), 4), (p + 2, int(speed), 4), (p, int(load), 2)]

    def status(self, servo_id, error, params=b''):
        """Return a status packet."""
        return status(servo_id, error, params)

    def ping_params(self, model):
        """Return the parameters of a ping's status packet: model number, firmware."""
        return model.number.to_bytes(2, 'little') + b'\x2d'

    def status_error(self, fault_bits):
        """Return the status packets' error byte: the alert bit while a fault is set."""
        return ALERT if fault_bits else 0

    hardware_error = 'hardware_error'   # the model's attribute of the Hardware Error Status

    def health(self, data, status_error, read_hardware_error):
        """Return (volts, celsius, error bits) from a read of voltage..temperature."""
        bits = read_hardware_error()
        return (data[0] | data[1] << 8) / 10.0, float(data[-1]), bits or 0


PROTOCOL = Dynamixel()
