# The translational experiment (paper sec. 5.2.1: a virtual fixture along world y, a 150 mm
# stroke back and forth) on the project's 7-DOF test arm (models/test_arms/, primitive
# geometry, est inertias), offline: no drake_models needed. The F/T chain of the PA10
# (mini45 + tool handle, wrench_source ft_sensor) is mounted on its flange. The other choices:
# robot.driver inverse_dynamics, robot.wrench_source observer (notebooks/any_arm.ipynb).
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
# The servo: a pure PI without friction (the PA10's integral leak and friction were set for
# the PA10 alone), at 15 Hz instead of the default 30 Hz. This light arm has no rotor
# inertia, so its mass matrix is far from diagonal (joints 1 and 3: M13 = 0.53 against
# M11 = 0.91, M33 = 0.39 kg m^2 at the start) and the servo's per-joint gains, set on the
# diagonal, act 13 times faster on the coupled mode (the largest eigenvalue of
# M^-1 diag(M)). With one cycle of dead time the discrete loop is stable up to 22.7 Hz here
# (20.4 Hz with the test gripper of test_arm7_finger.dmd.yaml); measured at 30 Hz: it
# latches SATURATED at 0.15 s. 15 Hz keeps a third in hand.
servo: { bandwidth_hz: 15.0 }
