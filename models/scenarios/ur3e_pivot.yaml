# The rotational experiment (paper sec. 5.2.2) on a UR3e from Drake's models: a pivot about
# world z through the F/T tool's tip (tcp: tool_tip, 155.7 mm beyond the flange), the tool
# 45 deg from the axis. The small UR3e (0.5 m reach) turns 90 deg of the cone from this start
# (a sweep of inverse-kinematics poses stops at 130 deg), out and back; the closed loop
# follows 80-86 deg of it (the hand lags), the joints at least 11 deg from their limits, no
# fault (measured, none, manual and autonomous).
name: ur3e_pivot
duration: 8.0   # the 0.5 s grasp, then one out-and-back pivot
X_WT:
  translation: [0.35, 0.0, 0.15]
  rotation: !Rpy { deg: [-135.0, 0.0, -90.0] }
robot:
  model: package://drake_models/ur_description/urdf/ur3e_cylinders_collision.urdf
  flange_frame: ur_tool0
  home_positions: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
  driver: joint_velocity_servo
  wrench_source: ft_sensor
start_offset: [0.0, 0.0, 0.0]
tcp: tool_tip
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type,
              angular_admittance: 0.5 }
fixture: { angular: [[0.0, 0.0, 1.0]], frame: world }
motion: { kind: pivot, axis: [0.0, 0.0, 1.0], amplitude: -1.5707963267948966, period: 7.5 }
