# The real cell's configuration, an example: copy it (cp config.hardware.example.yaml cell.yaml), fill in
# what your cell has, and pass it to every command (--config cell.yaml). docs/hardware.md goes through it
# step by step. Every key left out keeps the schema's default; `robot-app config --config cell.yaml`
# prints them all with their units and meaning. Units are SI (m, rad, s) unless a comment says otherwise.

backend: hardware                  # the robot; `--backend hil` runs the same file against the emulated cell

robot:
  name: lbr4_robotiq               # the only robot with a hardware backend (linear axis + LBR4+ + 2F-85)

scene:
  table:                           # the table in front of the robot: an obstacle for the collision checks
    center: [0.75, 0.0, -0.03]     # m, centre of the table box in the robot base frame
    size: [0.7, 1.2, 0.06]         # m, full extent x, y, z

trajectory:
  camera_direction: [1.0, 0.0, 0.0]  # unitless, rough direction from the ellipse centre to the camera
  ellipse:
    center: [0.70, 0.0, 0.40]      # m, where the object is turned, in front of the camera

camera:
  width: 736                       # px, the image the method works at (the left eye, after resizing)
  height: 414                      # px
  fps: 30.0                        # frames/s; `robot-app check` measures what the camera delivers

drivers:
  fri:                             # KUKA FRI 1.x over UDP, the PC side (docs/krl.md for the KRC side)
    host: 0.0.0.0                  # address the PC binds (the FRI network card's address, or all)
    port: 49938                    # UDP port; FRISOCK in the KRC's dlrrc.ini
    cycle: 0.004                   # s, FRI_CYCLE_MS of FRI_CAPTURE.dat; connect refuses a controller on another cycle
    min_quality: ok                # lowest link quality at which joint commands are sent
    link_loss_cycles: 10           # cycles without a measurement after which the link is lost (motion stops)
    realtime_priority: 20          # SCHED_FIFO priority of the FRI cycle process (CAP_SYS_NICE or rtprio); 0 = none
  robotiq:                         # Robotiq 2F-85 over Modbus RTU
    port: /dev/robotiq             # serial device: the udev rule's SYMLINK (docs/hardware.md), or /dev/ttyUSB0
    baudrate: 115200               # baud, 8N1
    slave_id: 9                    # Modbus slave id
    open_count: 3                  # counts fully open: set what `robot-app calibrate-gripper` prints
    closed_count: 230              # counts fully closed: set what `robot-app calibrate-gripper` prints
  axis:                            # the linear axis: a CiA 402 drive over CANopen
    interface: socketcan           # python-can interface: socketcan, pcan, kvaser, ...
    channel: can0                  # CAN interface at the drive's bitrate (ip link set can0 up type can bitrate N)
    node_id: 1                     # CANopen node id of the drive
    counts_per_metre: 1.0e6        # counts/m, position counts (0x6064, 0x607A) per metre of travel
    sign: 1                        # +1 | -1: +1 when the counts grow as the carriage moves toward +y (robot's left)
    homing_method: 35              # CiA 402: 35 where it stands becomes home (no motion), 17-30 limit/home switches
  camera:                          # the ZED as a UVC webcam
    source: 0                      # device index N of /dev/videoN (v4l2-ctl --list-devices), a video file or a URL
    zed_side_by_side: true         # frames hold both eyes side by side; the left eye is kept
    resize: true                   # 736x414 is no ZED mode: scale the delivered eye to camera.width x height
    latency: 0.05                  # s from exposure to capture, subtracted from each frame's timestamp

gripper:                           # how the capture grasps the object
  speed: 0.1                       # m/s, jaw speed (0.02..0.15)
  force: 60.0                      # N, grip force (20..235)

capture:
  robot_session: sessions/robot_only  # the robot-only session: learn-robot records it here (same plan, camera unmoved)

robot_seg:
  model: models/robot_seg.pt       # the robot network learn-robot trains and capture reads
