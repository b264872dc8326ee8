# servo_driver node defaults (docs/driver_contract.md); `servo_driver --help` lists the same.
servo_driver:
  ros__parameters:
    # joint names, as the learner's `joints`: order of the command array
    joints: [joint1, joint2]
    # PCA9685 channel (0..15) of each joint
    channels: [0, 1]
    # angle in rad at pulse_low_us, per joint (the learner's joint_low); commands are clamped to it
    joint_low: [-0.5, -0.5]
    # angle in rad at pulse_high_us, per joint (the learner's joint_high); commands are clamped to it
    joint_high: [0.5, 0.5]
    # servo pulse width in us at joint_low, per joint (calibration)
    pulse_low_us: [1200.0, 1200.0]
    # pulse width in us at joint_high, per joint; below pulse_low_us for a reversed servo
    pulse_high_us: [1800.0, 1800.0]
    # servo PWM frequency in Hz (hobby servos: 50)
    pwm_frequency: 50.0
    # I2C bus number: /dev/i2c-N (1 on a Raspberry Pi)
    i2c_bus: 1
    # 7-bit I2C address of the PCA9685 (64 = 0x40, no address jumpers)
    i2c_address: 64
    # 'pca9685' (smbus2 on i2c_bus) or 'mock' (in-memory register file, runs anywhere)
    hardware: pca9685
    # mock: CSV file register,value of every byte written; '' = none
    mock_log: ''
    # 'gpio' (quadrature on encoder_pins), 'serial' (a counter on serial_port, one integer per line) or 'none'
    encoder: gpio
    # gpio: BCM numbers of the A and B pins
    encoder_pins: [17, 27]
    # serial: port of the counting microcontroller (mock: a loop:// port instead)
    serial_port: '/dev/ttyACM0'
    # serial: baud rate
    serial_baud: 115200
    # count the other way (the wheel counts down when the robot moves forward)
    encoder_reverse: false
    # serial: a larger change between two counts is no motion: a counter reset if back near 0, else a glitch
    encoder_max_jump: 1000
    # joint_states and wheel_encoder rate in Hz
    publish_rate: 50.0
    # s without a valid command before on_timeout applies (0 = never)
    command_timeout: 1.0
    # after command_timeout: 'hold' the targets or 'relax' (PWM full off, servos limp) until the next command
    on_timeout: hold
    # angles in rad for start-up and shutdown, per joint; empty: start in the middle of the range, full off on shutdown
    rest_pose: []
