"""ROS-free hardware logic of the servo driver: PCA9685 board, wheel encoders, mock bus."""
