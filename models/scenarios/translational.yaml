# Paper section 5.2.1: translational virtual fixture along world y, TCP = flange, start on the
# target. `vfdrake reproduce` runs it with compensation none, manual (k_d 0.9) and autonomous
# (k_V 5); this file runs manual.
name: translational
duration: 12.0
X_WT:                      # paper: p = [621, 0, 548] mm, rpy = [-90, 0, -90] deg
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: manual
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0 }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
# mini45 DAQ: one sample every second servo period, 769 Hz (est: the sheet leaves the rate to
# the DAQ); 3.8 samples averaged per controller tick, half the Python cost of 1538 Hz.
sensor: { sample_period: 0.0013003901170351106 }
