# The translational experiment (paper sec. 5.2.1) on a Universal Robots UR3e from Drake's
# models (package://drake_models: online, or a local checkout named by DRAKE_MODELS). The UR's
# e-series has a force/torque sensor at its flange: wrench_source ft_sensor (the mini45 chain
# on a tool handle at the flange stands for it); its controller takes joint velocities
# (speedj): the JointVelocityServo.
name: ur3e_translational
duration: 12.0
X_WT:                      # the flange pointing down, 0.3 m out, 0.3 m up; start 50 mm to +y
  translation: [0.3, 0.05, 0.3]
  rotation: !Rpy { deg: [180.0, 0.0, -90.0] }
robot:
  model: package://drake_models/ur_description/urdf/ur3e_cylinders_collision.urdf
  flange_frame: ur_tool0   # z out of the flange (ur_ee_link's x is)
  home_positions: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
  driver: joint_velocity_servo
  wrench_source: ft_sensor
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: manual
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
