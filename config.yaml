# Default configuration: a full dry run in simulation. Units are SI (m, rad, s) unless a comment
# says otherwise; vectors are in the robot base frame (x toward the camera, z up, y to the left).
# Every key is validated: an unknown key, a wrong type or an out-of-range value is an error that
# names the key. Override any key on the command line: robot-app plan --set trajectory.n_points=50

backend: sim                       # sim | hil (real drivers against emulators) | hardware
seed: 0                            # integer seed for everything random (sim scene, sampling)

robot:
  name: lbr4_robotiq               # lbr4_robotiq (shipped URDF: linear axis + LBR4+ + 2F-85) | panda (example-robot-data)

scene:
  table:                           # obstacle for collision checks (and the table in simulation)
    center: [0.75, 0.0, -0.03]     # m, centre of the table box
    size: [0.7, 1.2, 0.06]         # m, full extent x, y, z

trajectory:                        # the paper's view trajectory (section 3.4, appendix Fibonacci)
  n_points: 301                    # Fibonacci lattice points N per pass
  camera_direction: [1.0, 0.0, 0.0]  # unitless, rough direction from the ellipse centre to the camera; no calibration
  up: [0.0, 0.0, 1.0]              # unitless, up vector for building rotations from forward vectors
  second_pass: true                # repeat every view with the gripper turned 180 deg about the tool axis
  axis_home: 0.0                   # m, linear-axis position the per-pose offset alternates around
  axis_offset: 0.02                # m, linear-axis shift alternated from pose to pose so the whole robot moves
  ellipse:                         # TCP positions, looped, roughly parallel to the image plane
    n_points: 20                   # n_e, points equally spaced by arc length
    center: [0.70, 0.0, 0.40]      # m
    semi_axes: [0.10, 0.06]        # m, along axis_u and axis_v
    axis_u: [0.0, 1.0, 0.0]        # unitless, first in-plane axis of the ellipse
    axis_v: [0.0, 0.0, 1.0]        # unitless, second in-plane axis (orthogonalised against axis_u)

ik:                                # damped least squares on Pinocchio's Jacobian
  max_iterations: 100              # iterations per start
  position_tolerance: 1.0e-4       # m
  rotation_tolerance: 1.0e-3       # rad
  damping: 1.0e-6                  # unitless, damping floor (added to the squared error)
  posture_tolerance: 2.0e-3        # rad, step size below which the pull toward the rest posture has settled
  rest_gain: 0.3                   # unitless (0..1), fraction of the distance to the rest posture pulled per step
  axis_weight: 1000.0              # unitless, cost of moving the linear axis relative to an arm joint
  limit_margin: 0.02               # rad (m for the axis), distance kept from every joint limit
  restarts: 8                      # further starts (rest posture, then perturbed rests) when one fails

planner:
  axis_slack: 0.05                 # m, how far IK may move the linear axis from its per-pose offset position
  check_collisions: true           # self and table collisions, at every view and densely along the motion
  on_unreachable: skip             # skip | refuse: what an unreachable or colliding view does to the plan
  max_unreachable_fraction: 0.05   # fraction (0..1) of skipped views above which no command moves the robot

motion:                            # jerk-limited timing (Ruckig); lists are per planning joint, axis first
  speed_factor: 0.4                # fraction (0..1] applied to every limit below
  max_velocity: null               # rad/s (m/s for the axis); null = the URDF's limits
  max_acceleration: [1.0, 3.0, 3.0, 3.5, 3.5, 5.0, 5.0, 5.0]   # rad/s^2 (m/s^2 for the axis)
  max_jerk: [5.0, 15.0, 15.0, 18.0, 18.0, 25.0, 25.0, 25.0]    # rad/s^3 (m/s^3 for the axis)
  waypoint_velocity_fraction: 0.6  # fraction (0..1) of the velocity limit a view may be passed at

camera:
  width: 736                       # px, image width the method works at
  height: 414                      # px, image height
  fps: 30.0                        # frames/s, nominal camera rate

drivers:
  fri:                             # KUKA FRI 1.x over UDP (PC side)
    host: 0.0.0.0                  # address the PC binds
    port: 49938                    # UDP port
    cycle: 0.004                   # s, FRI cycle the controller runs (1-100 ms)
    min_quality: ok                # bad | ok | perfect: lowest link quality at which joint commands are sent
  robotiq:                         # Robotiq 2F-85 over Modbus RTU
    port: /dev/ttyUSB0             # serial device
    baudrate: 115200               # baud
    slave_id: 9                    # Modbus slave id
  axis:                            # linear axis, CiA 402 drive over CANopen
    interface: socketcan           # python-can interface
    channel: can0                  # python-can channel
    node_id: 1                     # CANopen node id
