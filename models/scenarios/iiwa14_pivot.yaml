# The rotational experiment (paper sec. 5.2.2: a virtual fixture about world z through the
# tool tip, the tool 45 deg from the axis) on a KUKA LBR iiwa 14 from Drake's models, wrench
# from ExternalWrenchObserver, InverseDynamicsController driver. A full 360 deg cone is beyond
# the iiwa from this start: a sweep of inverse-kinematics poses along it stops at 195 deg,
# but the closed loop (the controller's damped least squares, from the start) reaches only
# about 83 deg: there the elbow nears its limit (q4 117 of 120 deg) and the wrist and
# shoulder their singularities (q6 6 deg, q2 16 deg), the joint command oscillates from
# tick to tick, the driver's torque steps reach the effort limits and the observer's
# SATURATED latches the controller (measured with 120 deg: at 4.6-5.3 s in each of none,
# manual, autonomous). The pivot turns 60 deg out and back (the elbow keeps 9 deg). The tip
# is 150 mm beyond the flange (no tool is mounted with the observer: a point of the flange
# body).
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
motion: { kind: pivot, axis: [0.0, 0.0, 1.0], amplitude: -1.0471975511965976, period: 10.0 }
