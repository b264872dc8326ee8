# gamepad node defaults (docs/hands_on.md); `gamepad --help` lists the same.
gamepad:
  ros__parameters:
    # the pad's evdev device (e.g. /dev/input/event5, or a /dev/input/by-id/ name); '' = the first gamepad found
    device: ''
    # the terminal's keys instead of a pad (over SSH, no display needed): b e-stop, s resume, p pause, x carry back, r intervene on/off, arrows the d-pad
    keyboard: false
    # Hz at which the state is published again while anything is held (joy_node: 20)
    autorepeat_rate: 20.0
    # an axis within this of 0 reads 0 (joy_node: 0.05)
    deadzone: 0.05
    # header.frame_id of the messages (joy_node: 'joy')
    frame_id: joy
