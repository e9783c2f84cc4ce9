# The rotational experiment (paper sec. 5.2.2) on a Franka Panda with its hand: a pivot about
# world z through the hand's TCP (103.4 mm beyond the flange), the hand 45 deg from the axis.
# The Panda's joint ranges allow 270 deg of the cone from this start (a sweep of inverse-
# kinematics poses stops at 310 deg), not 360: the pivot turns 270 deg out and back. Fingers
# held by the driver, wrench from ExternalWrenchObserver, InverseDynamicsController. The
# closed loop follows the whole 270 deg (measured: 267.5 deg reached, the joints keep at least
# 18.6 deg from their limits, no fault, with none, manual and autonomous).
name: panda_pivot
duration: 23.0   # the 0.5 s grasp, then one out-and-back pivot
X_WT:
  translation: [0.45, 0.0, 0.3]
  rotation: !Rpy { deg: [135.0, 0.0, 90.0] }
robot:
  model: package://drake_models/franka_description/urdf/panda_arm_hand.urdf
  flange_frame: panda_link8
  X_EC: { translation: [0.0, 0.0, 0.1034] }
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
           panda_joint6, panda_joint7]
  home_positions: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
  driver: inverse_dynamics
  wrench_source: observer
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type,
              angular_admittance: 0.5 }
fixture: { angular: [[0.0, 0.0, 1.0]], frame: world }
motion: { kind: pivot, axis: [0.0, 0.0, 1.0], amplitude: -4.71238898038469, period: 22.5 }
