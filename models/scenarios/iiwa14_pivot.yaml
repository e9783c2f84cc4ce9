# The rotational experiment (paper sec. 5.2.2: a virtual fixture about world z through the
# tool tip, the tool 45 deg from the axis) on a KUKA LBR iiwa 14 from Drake's models, wrench
# from ExternalWrenchObserver, InverseDynamicsController driver. A full 360 deg cone is beyond
# the iiwa's joint ranges from this start (a sweep of inverse-kinematics poses along it stops
# at 195 deg): the pivot turns 120 deg out and back. The tip is 150 mm beyond the flange (no
# tool is mounted with the observer: a point of the flange body). The station builds this
# robot once it takes the robot: field (issue 14, phase 2).
name: iiwa14_pivot
duration: 10.5   # the 0.5 s grasp, then one out-and-back pivot
X_WT:
  translation: [0.6, 0.0, 0.3]
  rotation: !Rpy { deg: [135.0, 0.0, 180.0] }
robot:
  model: package://drake_models/iiwa_description/urdf/iiwa14_no_collision.urdf
  flange_frame: iiwa_link_ee_kuka
  X_EC: { translation: [0.0, 0.0, 0.15] }   # m (est)
  home_positions: [0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0]
  driver: inverse_dynamics
  wrench_source: observer
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type,
              angular_admittance: 0.5 }
fixture: { angular: [[0.0, 0.0, 1.0]], frame: world }
motion: { kind: pivot, axis: [0.0, 0.0, 1.0], amplitude: -2.0943951023931953, period: 10.0 }
