"""The serial-bus servo vendors, by name: the one place a vendor's name maps to its protocol.

Each vendor module (:mod:`btac_ros.drivers.feetech`, :mod:`btac_ros.drivers.dynamixel`)
holds a ``PROTOCOL`` object with everything about that vendor (widths, addresses, decoding,
defaults, the id range, the models table); a third vendor is one new module, listed here.
"""
from btac_ros.drivers import dynamixel, feetech

PROTOCOLS = {p.name: p for p in (feetech.PROTOCOL, dynamixel.PROTOCOL)}
NAMES = tuple(PROTOCOLS)
"""The vendors' names: the values of servo_driver's ``hardware`` for a bus."""


def protocol(name):
    """Return the protocol object of vendor ``name`` (ValueError for an unknown one)."""
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise ValueError(f'vendor must be one of {", ".join(NAMES)}, got {name!r}') from None
