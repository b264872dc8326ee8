"""The camera set-up of the simulated floor, without PyBullet: sizes, ids, the marked area.

One source for :mod:`btac_ros.robots.camera` (which draws it) and for the marker tracker's
defaults (:mod:`btac_ros.control.tracker_config`). Marker images come from OpenCV.
"""

DICTIONARY = 'DICT_4X4_50'
FLOOR_IDS = (10, 11, 12, 13)     # at (x0, y0), (x1, y0), (x1, y1), (x0, y1)
MARKER_ID = 1
MARKER_SIZE = 0.06               # m, the robot's marker (black square)
FLOOR_MARKER_SIZE = 0.08         # m
MARKER_LIFT = 0.002              # m above the robot's top face
WIDTH, HEIGHT = 320, 240
FOV = 45.0                       # vertical field of view, degrees
CAMERA_HEIGHT = 1.0              # m above the floor
CAMERA_BACK = 0.3                # m back from the area's centre, per m of height
FLOOR_GREY = (0.55, 0.55, 0.55, 1.0)
# A unit square facing +z with texture coordinates 0..1: a marker plate.
QUAD_OBJ = ('v -0.5 -0.5 0\nv 0.5 -0.5 0\nv 0.5 0.5 0\nv -0.5 0.5 0\n'
            'vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n'
            'f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n')


def default_area():
    """Return the marked area (x0, y0, x1, y1) in m: 0.8 x 0.6 m, the robot near its -x end."""
    return (-0.15, -0.3, 0.65, 0.3)


def marker_image(marker_id, pixels, dictionary=DICTIONARY):
    """Return the marker's image, uint8 grey, with a white quiet zone of one cell."""
    import cv2
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    img = cv2.aruco.generateImageMarker(d, marker_id, pixels)
    cell = pixels // (d.markerSize + 2)
    return cv2.copyMakeBorder(img, cell, cell, cell, cell, cv2.BORDER_CONSTANT, value=255)


def plate_size(marker_size, dictionary=DICTIONARY):
    """Return the side (m) of a marker plate: the marker and its one-cell quiet zone."""
    import cv2
    bits = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)).markerSize
    return marker_size * (bits + 4) / (bits + 2)
