"""Feetech serial-bus servos (STS, SCS): packets, checksum, register tables, byte order.

One half-duplex line; an instruction packet and the addressed servo's status packet::

    instruction  FF FF  id  length  instruction  parameters...  checksum
    status       FF FF  id  length  error        parameters...  checksum

``length`` = number of parameters + 2; ``checksum`` = ~(id + length + instruction/error +
parameters) & 0xFF. Broadcast id 0xFE (no status answers). Words are little-endian on STS
and big-endian on SCS. Sync write (0x83): ``address, L, then (id, L data bytes) per servo``;
sync read (0x82, STS only): ``address, L, ids...``, each servo answers its status in turn.
Signed values (speed, load) are sign-magnitude: bit 15 (STS) or bit 10 (SCS load) is the sign.
"""
from dataclasses import dataclass

HEADER = b'\xff\xff'
BROADCAST = 0xFE
PING, READ, WRITE, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x82, 0x83
# Status error bits (scservo_sdk's ERRBIT_*).
ERR_VOLTAGE, ERR_ANGLE, ERR_OVERHEAT, ERR_OVERCURRENT, ERR_OVERLOAD = 1, 2, 4, 8, 32
ERRORS = {ERR_VOLTAGE: 'voltage', ERR_OVERHEAT: 'overheat', ERR_OVERCURRENT: 'overcurrent',
          ERR_OVERLOAD: 'overload', ERR_ANGLE: 'angle'}


@dataclass(frozen=True)
class Model:
    """One servo model: its number, resolution, byte order and register addresses."""

    name: str
    number: int
    ticks_per_turn: float   # ticks of present/goal position per 2 pi rad
    max_ticks: int          # the largest position value
    big_endian: bool
    sync_read: bool         # the firmware answers SYNC_READ
    load_sign_bit: int
    speed_unit: float       # rad/s per tick/s unit of present speed
    load_unit: float        # fraction of the stall torque per load unit
    stall_torque: float     # N m, at the rated voltage
    torque_enable: int = 40
    goal_position: int = 42
    torque_limit: int = 48       # 2 bytes, 0..torque_limit_max (EEPROM copy at 16)
    torque_limit_max: int = 1000
    present_position: int = 56   # then speed (58), load (60): 6 bytes read at once
    present_voltage: int = 62    # 0.1 V
    present_temperature: int = 63  # deg C
    model_number: int = 3
    return_delay: int = 7


MODELS = {
    # STS3215: 4096 ticks per turn; speed in ticks/s; load in 0.1 % of stall torque.
    'sts3215': Model('sts3215', 777, 4096.0, 4095, False, True, 15, 2 * 3.141592653589793 / 4096,
                     0.001, 1.9),
    # SCS0009: 1024 ticks over 300 degrees; words big-endian; no sync read in the firmware.
    'scs0009': Model('scs0009', 1284, 1024 * 360 / 300, 1023, True, False, 10,
                     2 * 3.141592653589793 / (1024 * 360 / 300), 0.001, 0.23),
}


def checksum(body):
    """Return the checksum of ``body`` (id, length, instruction or error, parameters)."""
    return ~sum(body) & 0xFF


def packet(servo_id, code, params=b''):
    """Return one instruction (or, with an error byte as ``code``, status) packet."""
    body = bytes([servo_id, len(params) + 2, code]) + bytes(params)
    return HEADER + body + bytes([checksum(body)])


def word(value, model):
    """Return the two bytes of ``value`` (0..65535) in the model's byte order."""
    lo, hi = value & 0xFF, (value >> 8) & 0xFF
    return bytes([hi, lo]) if model.big_endian else bytes([lo, hi])


def unword(data, model):
    """Return the 16-bit value of two bytes in the model's byte order."""
    return data[0] << 8 | data[1] if model.big_endian else data[0] | data[1] << 8


def signed(value, bit):
    """Return the signed value of a sign-magnitude field whose sign is ``bit``."""
    magnitude = value & ((1 << bit) - 1)
    return -magnitude if value & (1 << bit) else magnitude


def sign_magnitude(value, bit):
    """Return the sign-magnitude field of a signed ``value``."""
    return (1 << bit) | -value if value < 0 else value


def sync_write(address, length, items):
    """Return the SYNC_WRITE packet of ``items`` [(id, data bytes of ``length``)]."""
    params = bytearray([address, length])
    for servo_id, data in items:
        params.append(servo_id)
        params += data
    return packet(BROADCAST, SYNC_WRITE, params)


def parse(buffer):
    """Return (packet or None, bytes consumed) from the start of ``buffer``.

    A packet is (id, code, params, ok): ``ok`` is False for a wrong checksum. Garbage
    before a header is skipped (counted in the bytes consumed).
    """
    start = buffer.find(HEADER)
    if start < 0:
        return None, max(0, len(buffer) - 1)
    while start + 2 < len(buffer) and buffer[start + 2] == 0xFF:
        start += 1  # FF FF FF: the header ends at the last two
    if len(buffer) < start + 4:
        return None, start
    length = buffer[start + 3]
    end = start + 4 + length
    if length < 2:
        return None, start + 2
    if len(buffer) < end:
        return None, start
    body = bytes(buffer[start + 2:end - 1])
    ok = checksum(body) == buffer[end - 1]
    return (body[0], body[2], body[3:], ok), end


class Feetech:
    """Everything the driver, the fake bus and the config need to know of a Feetech bus.

    The bus client (:mod:`btac_ros.drivers.bus_client`), the fake bus
    (:mod:`btac_ros.drivers.fake_bus`) and the driver's config take this object
    (:data:`PROTOCOL`), found by name in :mod:`btac_ros.drivers.vendors`.
    """

    name = 'feetech'
    sdk_module = 'scservo_sdk'      # feetech-servo-sdk, the SDK LeRobot uses
    default_baud = 1000000
    default_model = 'sts3215'
    max_id = 253
    models = MODELS
    errors = ERRORS                 # status error bits -> names
    address_width = 1               # address and length fields of READ and SYNC packets
    goal_width = 2
    voltage_width = 1
    fake_voltage = 7.4              # a fake servo's supply (V): a 2S LiPo
    PING, READ, WRITE, SYNC_READ, SYNC_WRITE, BROADCAST = (PING, READ, WRITE, SYNC_READ,
                                                           SYNC_WRITE, BROADCAST)
    parse = staticmethod(parse)

    def packet_handler(self, sdk, models):
        """Return the SDK's packet handler for ``models`` (one byte order per bus)."""
        ends = {m.big_endian for m in models} or {False}
        if len(ends) > 1:
            raise ValueError('models: STS (little-endian) and SCS (big-endian) servos cannot '
                             'share one Feetech bus')
        return sdk.PacketHandler(1 if ends.pop() else 0)

    def check_models(self, models):
        """Return why ``models`` cannot share one bus, or None."""
        if len({m.big_endian for m in models}) > 1:
            return 'STS (little-endian) and SCS (big-endian) servos cannot share one bus'
        return None

    def byteorder(self, model):
        """Return the byte order of the model's words."""
        return 'big' if model.big_endian else 'little'

    def present_block(self, model):
        """Return (address, length) of present position, speed and load, read at once."""
        return model.present_position, 6

    def position_address(self, model):
        """Return the address of the present position."""
        return model.present_position

    def has_sync_read(self, model):
        """Return True when the model's firmware answers SYNC_READ."""
        return model.sync_read

    def encode(self, model, value, size):
        """Return the ``size`` bytes of ``value`` as the model writes them."""
        return word(value & 0xFFFF, model) if size == 2 else bytes([value & 0xFF])

    def decode_present(self, model, data):
        """Return (position ticks, speed, load) of a present block read."""
        return (unword(data[0:2], model), signed(unword(data[2:4], model), 15),
                signed(unword(data[4:6], model), model.load_sign_bit))

    def present_registers(self, model, ticks, speed, load):
        """Return [(address, value, size)] that set a servo's present position, speed, load."""
        p = model.present_position
        return [(p, int(ticks) & 0xFFFF, 2), (p + 2, sign_magnitude(int(speed), 15), 2),
                (p + 4, sign_magnitude(int(load), model.load_sign_bit), 2)]

    def status(self, servo_id, error, params=b''):
        """Return a status packet."""
        return packet(servo_id, error, params)

    def ping_params(self, model):
        """Return the parameters of a ping's status packet (none on Feetech)."""
        return b''

    def status_error(self, fault_bits):
        """Return the status packets' error byte of a servo with ``fault_bits``."""
        return fault_bits

    hardware_error = None           # no separate hardware error register: in the status

    def health(self, data, status_error, read_hardware_error):
        """Return (volts, celsius, error bits) from a read of voltage..temperature."""
        return data[0] / 10.0, float(data[-1]), status_error


PROTOCOL = Feetech()
