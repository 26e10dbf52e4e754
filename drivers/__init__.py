"""Device interfaces and the real drivers: FRI arm link, CANopen linear axis, Robotiq gripper, camera."""
