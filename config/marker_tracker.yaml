# marker_tracker node defaults (docs/camera_progress.md): the simulator's camera set-up; `marker_tracker --help` lists the same.
marker_tracker:
  ros__parameters:
    # the ArUco id of the robot's marker
    marker_id: 1
    # the robot marker's side (m); a detection whose side on the floor is off by half is refused
    marker_size: 0.06
    # the marker's height above the floor on the robot (m)
    marker_height: 0.0
    # the floor markers as id, x, y (m) per marker, at least four
    floor_markers: [10.0, -0.15, -0.3, 11.0, 0.65, -0.3, 12.0, 0.65, 0.3, 13.0, -0.15, 0.3]
    # OpenCV's ArUco dictionary of the markers
    dictionary: DICT_4X4_50
    # a V4L2 camera to open with OpenCV (e.g. /dev/video0); '' = subscribe camera/image_raw and camera/camera_info
    device: ''
    # device: the camera matrix K, 9 values row by row (from a calibration)
    camera_matrix: []
    # device: frames per s
    rate: 10.0
    # log each estimate as stamp_ns,x,y; '' = none
    csv_path: ''
