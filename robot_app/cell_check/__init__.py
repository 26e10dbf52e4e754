"""``robot-app check``: each device of the cell connected without moving it, the robot network and the
robot-only session, one line each with what was found and what to do when it is wrong."""
