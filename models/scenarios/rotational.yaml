# Paper section 5.2.2: rotational virtual fixture about world z through the tool tip (TCP),
# tool inclined 45 deg from the axis, a 360 deg pivot back and forth. `vfdrake reproduce` runs
# it with none, manual and autonomous; this file runs autonomous.
name: rotational
duration: 30.5   # the 0.5 s grasp, then one full out-and-back pivot (period est; varied x/÷ 3)
X_WT:                      # the paper's target point, tool axis 45 deg below horizontal (est)
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-135.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.0]
tcp: tool_tip
compensation: autonomous
# manual_coupling per_type: eqs. 15-17 on each 3-D block (forces correct position, moments
# orientation), chosen on the paper's TEXT, not on the numbers: sec. 6, "the translational and
# rotational movements are not directly coupled with each other"; sec. 4.2, "the compensation
# effect occurs only after the proper force is applied, though the act of rotating rather
# demands applied moments than forces". `vfdrake reproduce` also runs eq. 15 literally (one
# 6-D direction, manual_coupling joint) as the extra row manual_joint.
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type,
              angular_admittance: 0.5 }  # (est) peak ~1.3 N*m
fixture: { angular: [[0.0, 0.0, 1.0]], frame: world }
motion: { kind: pivot, axis: [0.0, 0.0, 1.0], amplitude: -6.283185307179586, period: 30.0 }
# mini45 DAQ at the servo rate, 1538 Hz (the FTSensorParams default; issue 4): see
# docs/fidelity.md for the wall time.
# PA10 velocity-mode driver (docs/fidelity.md). 30 Hz bandwidth and 1 cycle of dead time:
# the servo defaults (sheet, est). Coulomb friction 4 % of each effort cap (sheet: 3-5 %, est).
# integral_leak_time_constant: CHOSEN TO MATCH the translational "none" row's order of
# magnitude only (tried 8 / 4 / 3 / 2 / 1 s -> 2.3 / 4.2 / 5.4 / 7.7 / 13.9 mm, the last
# without friction; paper 6.46 mm); every other row is a prediction.
servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }
