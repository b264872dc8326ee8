"""A user's URDF as PyBullet needs it: xacro expanded, mesh URIs resolved, joints and links read.

Exporters (onshape-to-robot, fusion2urdf) and hand-written descriptions put meshes behind
``package://NAME/...`` URIs, ``file://`` URIs or paths relative to the URDF. PyBullet resolves
none of the first kind, so :func:`read_urdf` rewrites every mesh to an absolute path and, when
anything changed (or the file was xacro), writes the result once per process to a temporary
file that PyBullet loads. A URDF that needs no change is loaded as it is.

``package://NAME/`` resolves through ``packages`` ({NAME: folder}) or else to the nearest
folder above the URDF that holds a ``package.xml`` naming NAME (as a ROS workspace would).
"""
import atexit
import contextlib
from dataclasses import dataclass
import hashlib
import os
import pathlib
import shutil
import tempfile
import urllib.parse
import xml.etree.ElementTree as ET

XACRO_SUFFIXES = ('.xacro',)
SERVO_TYPES = ('revolute', 'prismatic')
SKIP_REASONS = {
    'fixed': 'fixed: no degree of freedom',
    'continuous': 'continuous: no limits, a passive joint (no motor holds it)',
    'floating': 'floating: not a servo',
    'planar': 'planar: not a servo',
}
_TEMP = {}


class UrdfError(ValueError):
    """A URDF that cannot be used: the message is one line naming the file and the cause."""


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint: type, parent and child links and ``<limit>`` (None where absent)."""

    name: str
    type: str
    parent: str
    child: str
    lower: float = None
    upper: float = None
    effort: float = None
    velocity: float = None


@dataclass(frozen=True)
class UrdfInfo:
    """What a robot file needs of a URDF.

    ``path`` is the file PyBullet loads (``source`` itself, or its resolved copy); ``links``
    maps each link name to its mass (None: no ``<inertial>``), in file order.
    """

    source: pathlib.Path
    path: pathlib.Path
    name: str
    links: dict
    joints: tuple
    base: str
    meshes: int

    def joint(self, name):
        """Return the :class:`UrdfJoint` called ``name`` (None if there is none)."""
        return next((j for j in self.joints if j.name == name), None)

    @property
    def total_mass(self):
        """Return the sum of the links' masses in kg."""
        return sum(m for m in self.links.values() if m is not None)


def _float(element, key):
    value = element.get(key) if element is not None else None
    return None if value is None else float(value)


def packages_above(folder):
    """Yield (name, folder) of each package.xml at or above ``folder``, nearest first."""
    for parent in (folder, *folder.parents):
        manifest = parent / 'package.xml'
        if manifest.is_file():
            try:
                name = ET.parse(manifest).getroot().findtext('name')
            except ET.ParseError:
                continue
            if name and name.strip():
                yield name.strip(), parent


@contextlib.contextmanager
def _ament_prefix(packages):
    """Let xacro's ``$(find NAME)`` see ``packages`` ({NAME: folder}): a temporary ament index.

    The layout ament_index_python reads: ``share/ament_index/resource_index/packages/NAME``
    and ``share/NAME`` (here a link to the folder), first on AMENT_PREFIX_PATH.
    """
    with tempfile.TemporaryDirectory(prefix='btac_ament_') as prefix:
        index = pathlib.Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
        index.mkdir(parents=True)
        for name, folder in packages.items():
            (index / name).touch()
            (pathlib.Path(prefix) / 'share' / name).symlink_to(pathlib.Path(folder).resolve())
        saved = os.environ.get('AMENT_PREFIX_PATH')
        os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(filter(None, (prefix, saved)))
        try:
            yield
        finally:
            if saved is None:
                os.environ.pop('AMENT_PREFIX_PATH')
            else:
                os.environ['AMENT_PREFIX_PATH'] = saved


def expand(path, packages=None):
    """Return the URDF text of ``path``: the file itself, or its xacro expansion.

    xacro's ``$(find NAME)`` resolves through ``packages`` and the package.xml above the file.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise UrdfError(f'URDF file not found: {path}')
    if path.suffix not in XACRO_SUFFIXES:
        return path.read_text()
    import xacro
    known = dict(list(packages_above(path.resolve().parent))[:1])  # the file's own package
    known.update(packages or {})
    try:
        with _ament_prefix(known):
            return xacro.process_file(str(path)).toxml()
    except Exception as exc:  # xacro raises its own, XML and name errors: its message counts
        raise UrdfError(f'xacro {path}: {" ".join(str(exc).split())}') from None


def package_root(name, start, packages):
    """Return the folder of package ``name``: ``packages[name]``, or a package.xml above."""
    if name in packages:
        return pathlib.Path(packages[name])
    return next((folder for found, folder in packages_above(start) if found == name), None)


def resolve_uri(uri, folder, packages):
    """Return the absolute path of mesh ``uri`` seen from a URDF in ``folder`` (None: unknown)."""
    if uri.startswith('package://'):
        name, _, rest = uri[len('package://'):].partition('/')
        root = package_root(name, folder, packages)
        return None if root is None else (root / urllib.parse.unquote(rest)).resolve()
    if uri.startswith('file://'):
        return pathlib.Path(urllib.parse.unquote(urllib.parse.urlparse(uri).path)).resolve()
    return (folder / uri).resolve()


def _temp_dir():
    if 'dir' not in _TEMP:
        _TEMP['dir'] = pathlib.Path(tempfile.mkdtemp(prefix='btac_urdf_'))
        atexit.register(shutil.rmtree, _TEMP['dir'], True)
    return _TEMP['dir']


def read_urdf(path, packages=None):
    """Return the :class:`UrdfInfo` of a URDF or xacro file (UrdfError: one line)."""
    source = pathlib.Path(path).resolve()
    packages = {k: pathlib.Path(v) for k, v in (packages or {}).items()}
    text = expand(source, packages)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(f'URDF {source} is not XML: {exc}') from None
    if root.tag != 'robot':
        raise UrdfError(f'URDF {source}: the root element is <{root.tag}>, not <robot>')
    folder, changed, meshes = source.parent, source.suffix in XACRO_SUFFIXES, 0
    links = {}
    for link in root.findall('link'):
        name = link.get('name')
        mass = link.find('inertial/mass')
        links[name] = None if mass is None else float(mass.get('value', 0.0))
        for mesh in link.iter('mesh'):
            uri = mesh.get('filename', '')
            found = resolve_uri(uri, folder, packages)
            if found is None:
                raise UrdfError(f"URDF {source}: link '{name}': no package for mesh {uri} "
                                "(add it to the robot file's packages, or a package.xml "
                                'above the URDF)')
            if not found.is_file():
                raise UrdfError(f"URDF {source}: link '{name}': mesh file not found: {found} "
                                f'({uri})')
            meshes += 1
            if str(found) != uri:
                mesh.set('filename', str(found))
                changed = True
    if not links:
        raise UrdfError(f'URDF {source} has no <link>')
    joints = []
    for joint in root.findall('joint'):
        limit = joint.find('limit')
        joints.append(UrdfJoint(
            joint.get('name'), joint.get('type'), joint.find('parent').get('link'),
            joint.find('child').get('link'), _float(limit, 'lower'), _float(limit, 'upper'),
            _float(limit, 'effort'), _float(limit, 'velocity')))
    children = {j.child for j in joints}
    bases = [name for name in links if name not in children]
    if len(bases) != 1:
        raise UrdfError(f'URDF {source}: {len(bases)} root links {bases}: a robot is one tree')
    load = source
    if changed:
        # One element per line: PyBullet misreads mesh paths on very long lines (a variant
        # of a one-line xacro expansion failed to load).
        ET.indent(root)
        data = ET.tostring(root, encoding='unicode')
        digest = hashlib.sha1(data.encode()).hexdigest()[:12]
        load = _temp_dir() / f'{source.name.split(".")[0]}.{digest}.urdf'
        if not load.exists():
            load.write_text(data)
    return UrdfInfo(source, load, root.get('name', source.stem), links, tuple(joints),
                    bases[0], meshes)
