# region_cone.yaml's region trial on the project's 7-DOF test arm (models/test_arms/,
# offline): a 15 deg cone with its apex 100 mm above the start, the hand pushing 80 mm
# along y and back. Beyond the paper.
name: test_arm7_region_cone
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
region: { shape: cone, apex: [0.55, -0.075, 0.4], axis: [0.0, 0.0, -1.0], half_angle: 0.2618 }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.08, period: 10.0 }   # m, s (est)
# The servo as in test_arm7_translational.yaml (15 Hz: that file says why).
servo: { bandwidth_hz: 15.0 }
