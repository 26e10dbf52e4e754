# Cells set up the way real cells differ from the default one, and objects beyond the household
# set. Settings of the method are chosen on the tune cells only; the test cells, and their
# objects, are only measured. robot-app evaluate --suite cells [--cells NAME,...]
# Each camera stands where an operator would put it: turned toward it, the planner holds the
# views about its ellipse centre (robot_app/planning/placement.py); the camera is aimed loosely at
# them (a few cm off) and its direction given loosely (3 deg off in azimuth, 2 in elevation).
about: >-
  Six simulated cells: camera placed around and above the robot at other distances and fields of
  view, generated and plain walls, dim and bright light, a stronger change of light between
  sessions, a noisier sensor, clutter behind the robot and a person passing during the capture.
  Tune: left_low_plain, cluttered_person; test: the other four, with objects no setting was chosen on.
set:
  # every cell's robot network gets all its steps, however loaded the machine is; 550 of them, not
  # 1100: with the robot prior the mask's IoU is the same (docs/evaluation.md, the robot mask)
  - robot_seg.training.time_budget_s=null
  - robot_seg.training.steps=550
cells:
  left_low_plain:
    split: tune
    about: camera 28 deg to the other side and 10 deg lower, plain walls, noise 3, light change 0.2
    objects: [lego, random_042]
    set:
      - sim.camera.position=[1.09, -0.48, 0.23]
      - sim.camera.look_at=[0.66, -0.32, 0.35]
      - trajectory.camera_direction=[0.9, -0.42, -0.14]
      - sim.background.kind=plain
      - sim.background.color=[0.62, 0.66, 0.7]
      - sim.sensor.noise=3.0
      - sim.sensor.illumination_change=0.2
  cluttered_person:
    split: tune
    about: clutter behind the robot, a person walking past during every session, light from the left, dimmer
    objects: [jenga, random_333]
    set:
      - seed=5
      - sim.clutter.count=12
      - sim.distractor.enabled=true
      - sim.light_direction=[-0.5, 0.6, 1.0]
      - sim.light_gain=0.85
  side_high:
    split: test
    about: camera 33 deg to the side and 13 deg higher, other wall textures, noise 4, light change 0.3
    objects: [teddy, pybullet_data/bunny.obj]
    set:
      - sim.camera.position=[1.02, 0.62, 0.7]
      - sim.camera.look_at=[0.59, 0.3, 0.61]
      - trajectory.camera_direction=[0.84, 0.48, 0.26]
      - seed=11
      - sim.sensor.noise=4.0
      - sim.sensor.illumination_change=0.3
  far_narrow:
    split: test
    about: camera 85 cm away (53 in the default cell) with a 32 deg field of view, dark plain walls, dim light (0.6), light change 0.25
    objects: [torus, random_505]
    set:
      - sim.camera.position=[1.52, 0.2, 0.51]
      - sim.camera.look_at=[0.71, 0.05, 0.49]
      - trajectory.camera_direction=[0.99, 0.1, 0.09]
      - seed=23
      - sim.camera.fov_deg=32.0
      - sim.background.kind=plain
      - sim.background.color=[0.3, 0.28, 0.26]
      - sim.light_gain=0.6
      - sim.sensor.illumination_change=0.25
  close_wide_noisy:
    split: test
    about: camera 42 cm away with a 65 deg field of view, other wall textures, bright light (1.25), noise 6, light change 0.35
    objects: [soccerball, random_727]
    set:
      - sim.camera.position=[1.1, -0.08, 0.54]
      - sim.camera.look_at=[0.7, -0.08, 0.53]
      - trajectory.camera_direction=[0.99, -0.09, 0.14]
      - seed=37
      - sim.camera.fov_deg=65.0
      - sim.light_gain=1.25
      - sim.sensor.noise=6.0
      - sim.sensor.illumination_change=0.35
  busy_background:
    split: test
    about: camera 15 deg to the other side and 10 deg higher, a cluttered room, a person passing quickly, light from the side
    objects: [random_250, random_612]
    set:
      - sim.camera.position=[1.19, -0.35, 0.65]
      - sim.camera.look_at=[0.65, -0.22, 0.58]
      - trajectory.camera_direction=[0.93, -0.3, 0.21]
      - seed=41
      - sim.clutter.count=20
      - sim.distractor.enabled=true
      - sim.distractor.speed=1.4
      - sim.light_direction=[0.2, 0.9, 0.6]
      - sim.sensor.illumination_change=0.25
