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
    # 'pca9685' (smbus2 on i2c_bus), 'mock' (in-memory register file, runs anywhere), or a serial servo bus: 'feetech' (STS, SCS) or 'dynamixel' (X, protocol 2.0)
    hardware: pca9685
    # feetech/dynamixel: the bus adapter's serial port
    port: '/dev/ttyUSB0'
    # feetech/dynamixel: bus baud rate (0 = the vendor default: 1000000 for Feetech, 57600 for Dynamixel)
    baudrate: 0
    # feetech/dynamixel: bus id of each joint, in joints order
    ids: [1, 2]
    # feetech/dynamixel: servo model per joint, or one for all: 'sts3215', 'scs0009' (Feetech), 'xl330-m288', 'xl430-w250' (Dynamixel); empty: sts3215 or xl430-w250
    models: []
    # feetech/dynamixel: goal/present position in ticks at joint_low, per joint (btac servos calibrate)
    ticks_low: [1722, 1722]
    # feetech/dynamixel: ticks at joint_high, per joint; below ticks_low for a reversed servo
    ticks_high: [2374, 2374]
    # feetech/dynamixel: a servo above this (deg C) is held, torque off
    max_temperature: 70.0
    # feetech/dynamixel: a servo below this supply (V) is held, torque off
    min_voltage: 4.5
    # feetech/dynamixel: a servo above this supply (V) is held, torque off
    max_voltage: 12.6
    # feetech/dynamixel: torque limit, 0..1 of the model's range
    torque_limit: 1.0
    # feetech/dynamixel: a read without a status packet is retried this many times
    retries: 2
    # mock: CSV file register,value of every byte written; '' = none
    mock_log: ''
    # 'gpio' (quadrature on encoder_pins), 'serial' (a counter on serial_port, one integer per line), 'none', or 'auto': gpio beside a PCA9685 (a Raspberry Pi, sec. 5), none on a serial bus (a PC: no GPIO; set serial for a wheel)
    encoder: auto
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
    # configure and activate at start; false: a managed node that waits in unconfigured for ~/change_state
    autostart: true
