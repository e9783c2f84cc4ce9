# Paper section 5.1: manual compensation from a 6 mm offset along z, fixture along world y,
# c_V = 0. `vfdrake reproduce` runs it for each k_d of the sweep; this file runs k_d = 0.5.
name: kd_sweep
duration: 6.0   # s (est: chosen for the compute budget; vfdrake sensitivity varies it x/÷ 2)
X_WT:                      # paper: p_TAR = [621, 0, 548] mm, rpy = [-90, 0, -90] deg
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.006]   # paper: p_EE = [621, 0, 554] mm
tcp: flange
compensation: manual
# manual_coupling per_type: eqs. 15-17 on each 3-D block (forces correct position, moments
# orientation), chosen on the paper's TEXT, not on the numbers: sec. 6, "the translational and
# rotational movements are not directly coupled with each other"; sec. 4.2, "the compensation
# effect occurs only after the proper force is applied, though the act of rotating rather
# demands applied moments than forces". The sweep runs per_type only (the translational and
# rotational protocols also run eq. 15 literally, manual_coupling joint, as row manual_joint).
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.5, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
# mini45 DAQ at the servo rate, 1538 Hz (the FTSensorParams default; issue 4): see
# docs/fidelity.md for the wall time.
# PA10 velocity-mode driver (docs/fidelity.md). 30 Hz bandwidth and 1 cycle of dead time:
# the servo defaults (sheet, est). Coulomb friction 4 % of each effort cap (sheet: 3-5 %, est).
# integral_leak_time_constant: CHOSEN TO MATCH the translational "none" row's order of
# magnitude only (tried 8 / 4 / 3 / 2 / 1 s -> 2.3 / 4.2 / 5.4 / 7.7 / 13.9 mm, the last
# without friction; paper 6.46 mm); every other row is a prediction.
servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }
