# The translational experiment (paper sec. 5.2.1: a virtual fixture along world y, a 150 mm
# stroke back and forth) on the project's 7-DOF test arm (models/test_arms/, primitive
# geometry, est inertias), offline: no drake_models needed. The F/T chain of the PA10
# (mini45 + tool handle, wrench_source ft_sensor) is mounted on its flange. The station builds
# this robot once it takes the robot: field (issue 14, phase 2); LoadScenario and AddRobot
# accept it today. The other driver: robot.driver inverse_dynamics.
name: test_arm7_translational
duration: 12.0
X_WT:                      # the flange pointing down, 0.55 m out, 0.3 m up; start 75 mm to -y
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
compensation: manual
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
# The servo's defaults (a pure PI, no friction): the PA10's integral leak and friction were
# set for the PA10 alone.
