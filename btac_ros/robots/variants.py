"""Randomized robots: a ``variant`` seed draws one physical variation of a simulated crawler.

Variant 0 is the robot as shipped. Any other seed draws, uniformly and independently:

==================  =========================================================================
floor friction      x [0.5, 1.5] (Bullet multiplies the floor's and the link's frictions)
link masses         x [0.7, 1.3] per link (its inertia scales with it)
servo speed         x [0.6, 1.2] of ``max_speed`` (one servo type: all joints)
servo lag           [0, 0.04] s before a new target takes effect (dead time of a hobby
                    servo's control loop and its 20 ms PWM frame), whole physics steps
link lengths        x [0.9, 1.1] per link: every position inside the link (shapes, centre of
                    mass, the joints it carries), its boxes and meshes; the inertia goes
                    with the square. Spheres (feet, tips) and cylinders keep their size.
joint offsets       +-0.05 rad per servo joint: the horn sits off by that angle, so the joint
                    turns to target + offset and the servo reports the angle - offset
==================  =========================================================================

``scale`` K (held-out seeds only: out-of-distribution robots) widens every range K times
around the robot as built: a drawn factor f becomes f^K (friction [0.25, 2.25] at K = 2), a
drawn lag or offset v becomes K v. The draws themselves do not change, so K = 1 is the
ordinary variant.

Seeds :data:`HELD_OUT` (1000) and up are held out for measurement: no tuning, no
pretraining and no choice may read them. :func:`training_seed` and :func:`validation_seed`
are the only ways ``btac pretrain`` gets a variant, and both refuse a held-out seed.
"""
from dataclasses import dataclass
import xml.etree.ElementTree as ET

import numpy as np

HELD_OUT = 1000
"""Variant seeds >= HELD_OUT are for measurement only."""
VALIDATION = 500
"""Variant seeds VALIDATION..HELD_OUT-1 are for validation runs, 1..VALIDATION-1 for training."""
RANGES = {'friction': (0.5, 1.5), 'mass': (0.7, 1.3), 'speed': (0.6, 1.2), 'lag': (0.0, 0.04),
          'length': (0.9, 1.1), 'offset': (-0.05, 0.05)}
FACTORS = ('friction', 'mass', 'speed', 'length')
"""The ranges of factors (1 = as built); the others add to the robot as built (0)."""


@dataclass(frozen=True)
class Variant:
    """One drawn robot: factors per link (URDF order) and per servo joint; 1 and 0 = as built."""

    seed: int = 0
    scale: float = 1.0
    friction: float = 1.0
    masses: tuple = ()
    speed: float = 1.0
    lag: float = 0.0
    lengths: tuple = ()
    offsets: tuple = ()

    @property
    def identity(self):
        """Return True for the robot as shipped (nothing changed)."""
        return self.seed == 0


def link_names(urdf_path):
    """Return the link names of a URDF file, in file order."""
    return tuple(link.get('name') for link in ET.parse(urdf_path).getroot().iter('link'))


def draw_variant(seed, urdf_path, n_joints, scale=1.0):
    """Return the :class:`Variant` of ``seed`` (0: the robot as shipped) for a robot's URDF.

    ``scale`` K != 1 widens every range K times (module doc); held-out seeds only.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'variant must be an integer >= 0, got {seed!r}')
    seed = int(seed)
    check_scale(scale, seed)
    if seed == 0:
        return Variant()
    n_links = len(link_names(urdf_path))
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x7a7]))

    def draw(name, size=None):
        low, high = RANGES[name]
        values = rng.uniform(low, high, size)
        values = values ** scale if name in FACTORS else values * scale
        return float(values) if size is None else tuple(float(v) for v in values)

    return Variant(seed, float(scale), friction=draw('friction'), masses=draw('mass', n_links),
                   speed=draw('speed'), lag=draw('lag'), lengths=draw('length', n_links),
                   offsets=draw('offset', n_joints))


def _scale_xyz(element, factor):
    xyz = element.get('xyz')
    if xyz is not None:
        element.set('xyz', ' '.join(f'{float(v) * factor:.6g}' for v in xyz.split()))


def variant_urdf(urdf_path, variant):
    """Return the URDF text of ``variant``: link masses, inertias and lengths scaled."""
    tree = ET.parse(urdf_path)
    root = tree.getroot()
    links = list(root.iter('link'))
    factor = {link.get('name'): (m, s)
              for link, m, s in zip(links, variant.masses, variant.lengths)}
    for link in links:
        mass_factor, length = factor[link.get('name')]
        for origin in link.iter('origin'):
            _scale_xyz(origin, length)
        for box in link.iter('box'):
            box.set('size', ' '.join(f'{float(v) * length:.6g}' for v in box.get('size').split()))
        for mesh in link.iter('mesh'):
            scale = (mesh.get('scale') or '1 1 1').split()
            mesh.set('scale', ' '.join(f'{float(v) * length:.6g}' for v in scale))
        mass = link.find('inertial/mass')
        if mass is not None:
            mass.set('value', f'{float(mass.get("value")) * mass_factor:.6g}')
        inertia = link.find('inertial/inertia')
        if inertia is not None:
            for key, value in inertia.attrib.items():
                inertia.set(key, f'{float(value) * mass_factor * length ** 2:.6g}')
    for joint in root.iter('joint'):
        _, length = factor[joint.find('parent').get('link')]
        origin = joint.find('origin')
        if origin is not None:
            _scale_xyz(origin, length)
    return ET.tostring(root, encoding='unicode')


def check_scale(scale, seed):
    """Raise ValueError unless ``scale`` is a number > 0, and 1 for a seed that is not held out."""
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not scale > 0 \
            or not np.isfinite(scale):
        raise ValueError(f'variant scale must be a number > 0, got {scale!r}')
    if scale != 1 and seed < HELD_OUT:
        raise ValueError(f'variant scale {scale:g} is for held-out variants ({HELD_OUT} and up) '
                         f'only, not variant {seed}')


def training_seed(k):
    """Return the variant seed of the k-th pretraining run (1 + k; never held out)."""
    return _checked(1 + k, VALIDATION, 'training')


def validation_seed(k):
    """Return the variant seed of the k-th validation run (VALIDATION + k; never held out)."""
    return _checked(VALIDATION + k, HELD_OUT, 'validation')


def _checked(seed, limit, what):
    if not 0 < seed < limit:
        raise ValueError(f'{what} variant {seed} is outside its range (below {limit}; seeds '
                         f'{HELD_OUT} and up are held out)')
    return seed
