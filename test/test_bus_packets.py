"""Golden packets of the servo vendors' protocols: bytes from the datasheets, no SDK needed."""
from btac_ros.drivers import dynamixel as dx
from btac_ros.drivers import feetech as ft

STS = ft.MODELS['sts3215']


def test_feetech_sync_write_of_two_goals_is_these_bytes():
    # FF FF, broadcast FE, length (2 + 1) * 2 + 4 = 10, SYNC_WRITE 83, Goal_Position 42 (2A),
    # 2 bytes each: id 1 goal 2048 (00 08, little-endian), id 2 goal 1024 (00 04);
    # checksum ~(FE + 0A + 83 + 2A + 02 + 01 + 00 + 08 + 02 + 00 + 04) & FF = 39.
    packet = ft.sync_write(STS.goal_position, 2, [(1, ft.word(2048, STS)),
                                                  (2, ft.word(1024, STS))])
    assert packet == bytes.fromhex('ff ff fe 0a 83 2a 02 01 00 08 02 00 04 39')


def test_scs_words_are_big_endian_and_sts_little():
    scs = ft.MODELS['scs0009']
    assert ft.word(0x1234, STS) == b'\x34\x12' and ft.word(0x1234, scs) == b'\x12\x34'
    assert ft.unword(b'\x12\x34', scs) == 0x1234
    assert ft.signed(ft.sign_magnitude(-300, 15), 15) == -300
    assert ft.signed(ft.sign_magnitude(-300, 10), 10) == -300


def test_dynamixel_packets_match_the_e_manual_examples():
    # Robotis e-manual, Protocol 2.0, Ping (ID 1) and its status (XM430: model 1030,
    # firmware 38), Read of Present Position (132, 4 bytes), Write of Goal Position 512.
    assert dx.packet(1, dx.PING) == bytes.fromhex('ff ff fd 00 01 03 00 01 19 4e')
    assert dx.status(1, 0, bytes.fromhex('06 04 26')) == \
        bytes.fromhex('ff ff fd 00 01 07 00 55 00 06 04 26 65 5d')
    assert dx.packet(1, dx.READ, bytes.fromhex('84 00 04 00')) == \
        bytes.fromhex('ff ff fd 00 01 07 00 02 84 00 04 00 1d 15')
    assert dx.packet(1, dx.WRITE, bytes.fromhex('74 00 00 02 00 00')) == \
        bytes.fromhex('ff ff fd 00 01 09 00 03 74 00 00 02 00 00 ca 89')


def test_dynamixel_byte_stuffing_round_trips_and_the_crc_checks():
    params = bytes.fromhex('74 00 ff ff fd 00')
    packet = dx.packet(3, dx.WRITE, params)
    assert b'\xff\xff\xfd\xfd' in packet[7:]   # stuffed
    found, used = dx.parse(b'\x00\x12' + packet)
    assert used == len(packet) + 2 and found == (3, dx.WRITE, params, True)
    bad = packet[:-1] + bytes([packet[-1] ^ 1])
    assert dx.parse(bad)[0][3] is False


def test_feetech_parse_skips_garbage_and_flags_a_bad_checksum():
    packet = ft.packet(5, ft.READ, bytes([56, 6]))
    found, used = ft.parse(b'\x01\x02' + packet)
    assert found == (5, ft.READ, bytes([56, 6]), True) and used == len(packet) + 2
    assert ft.parse(packet[:-1] + b'\x00')[0][3] is False
    assert ft.parse(packet[:-2]) == (None, 0)   # incomplete: wait for more
