# The translational experiment (paper sec. 5.2.1) on a Franka Panda with its hand from Drake's
# models (package://drake_models: online, or a local checkout named by DRAKE_MODELS). The
# hand's two finger joints are on the same plant: the controller drives the seven arm joints
# only (robot.joints) and the driver holds the fingers where they are. Joint torque sensing,
# no wrist sensor: the wrench comes from ExternalWrenchObserver; torque-controlled drive:
# Drake's InverseDynamicsController.
name: panda_translational
duration: 12.0
X_WT:                      # the flange pointing down, 0.4 m out, 0.4 m up; start 75 mm to -y
  translation: [0.4, -0.075, 0.4]
  rotation: !Rpy { deg: [180.0, 0.0, -45.0] }
robot:
  model: package://drake_models/franka_description/urdf/panda_arm_hand.urdf
  flange_frame: panda_link8
  X_EC: { translation: [0.0, 0.0, 0.1034] }   # m: the Franka hand's TCP (Franka's docs)
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
           panda_joint6, panda_joint7]
  home_positions: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]   # Franka's ready pose
  driver: inverse_dynamics
  wrench_source: observer
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: manual
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
