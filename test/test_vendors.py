"""One protocol object per servo vendor, found by name only in drivers/vendors.py."""
import ast
import pathlib

import pytest

from btac_ros.drivers import dynamixel, feetech, vendors

ROOT = pathlib.Path(__file__).resolve().parents[1]


def vendor_comparisons(path):
    """Yield the lines where a vendor's name is compared (==, !=, in) in a Python file."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Compare):
            for part in (node.left, *node.comparators):
                names = [part] + (list(part.elts) if isinstance(part, (ast.Tuple, ast.List,
                                                                        ast.Set)) else [])
                if any(isinstance(n, ast.Constant) and n.value in vendors.NAMES for n in names):
                    yield node.lineno


def test_no_vendor_name_is_compared_outside_the_registry():
    found = [f'{path.relative_to(ROOT)}:{line}'
             for path in sorted((ROOT / 'btac_ros').rglob('*.py'))
             if path != ROOT / 'btac_ros' / 'drivers' / 'vendors.py'
             for line in vendor_comparisons(path)]
    assert not found, 'vendor names compared outside drivers/vendors.py: ' + ', '.join(found)


def test_the_check_finds_a_comparison(tmp_path):
    path = tmp_path / 'x.py'
    path.write_text("if hardware == 'feetech':\n    pass\nok = vendor in ('dynamixel', 'x')\n")
    assert list(vendor_comparisons(path)) == [1, 3]


def test_every_vendor_offers_the_same_interface():
    public = [{k for k in dir(p) if not k.startswith('_')} for p in vendors.PROTOCOLS.values()]
    assert public[0] == public[1] and {'default_baud', 'max_id', 'models', 'decode_present',
                                       'present_registers', 'status', 'health'} <= public[0]
    assert vendors.protocol('feetech') is feetech.PROTOCOL
    assert vendors.protocol('dynamixel') is dynamixel.PROTOCOL
    for p in vendors.PROTOCOLS.values():
        assert p.default_model in p.models


@pytest.mark.parametrize('name, model', [('feetech', 'sts3215'), ('feetech', 'scs0009'),
                                         ('dynamixel', 'xl430-w250')])
def test_present_registers_decode_back(name, model):
    p = vendors.protocol(name)
    m = p.models[model]
    registers = bytearray(256)
    for address, value, size in p.present_registers(m, 1000, -30, 25):
        registers[address:address + size] = (value % (1 << 8 * size)).to_bytes(
            size, p.byteorder(m))
    address, length = p.present_block(m)
    assert p.decode_present(m, bytes(registers[address:address + length])) == (1000, -30, 25)


def test_an_unknown_vendor_is_one_line():
    with pytest.raises(ValueError, match="vendor must be one of feetech, dynamixel, got 'x'"):
        vendors.protocol('x')
