# path_arc.yaml's curved-path trial on the project's 7-DOF test arm (models/test_arms/,
# offline): a quarter circle of 100 mm radius from test_arm7_translational's target, the
# hand pushing 120 mm of arc along it and back. Beyond the paper.
name: test_arm7_path_arc
duration: 12.0
X_WT:                      # the flange pointing down, 0.55 m out, 0.3 m up
  translation: [0.55, -0.075, 0.3]
  rotation: !Rpy { deg: [180.0, 0.0, 180.0] }
robot:
  model: package://vfdrake/test_arms/test_arm7.urdf
  flange_frame: link7
  home_positions: [0.0, 0.8, 0.0, 1.5, 0.0, 0.84, 0.0]   # rad: near the target, elbow up
  driver: joint_velocity_servo
  wrench_source: ft_sensor
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [], frame: world }
path:
  waypoints:               # m: centre [0.45, -0.075, 0.3], radius 0.1, every 15 deg
    - [0.55, -0.075, 0.3]
    - [0.54659, -0.04912, 0.3]
    - [0.5366, -0.025, 0.3]
    - [0.52071, -0.00429, 0.3]
    - [0.5, 0.0116, 0.3]
    - [0.47588, 0.02159, 0.3]
    - [0.45, 0.025, 0.3]
  ends: stop
motion: { kind: path, amplitude: 0.12, period: 10.0 }   # m of arc, s (est)
# The servo as in test_arm7_translational.yaml (15 Hz: that file says why).
servo: { bandwidth_hz: 15.0 }
