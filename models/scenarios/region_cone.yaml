# Beyond the paper (vfdrake studies' region trial): a region fixture, the cone a tool pivoting
# about a trocar sweeps: apex 100 mm above the start, axis straight down, half angle 15 deg
# (26.8 mm of radius at the start's depth). Inside, the tool moves freely; outside, the
# cone's outward normal joins V and the compensation brings it back 1 mm inside. The hand
# pushes 80 mm along world y and back (10 s), well beyond the cone on one side (40 mm in
# --quick, still beyond). `vfdrake studies` runs it with none, manual and autonomous; this
# file runs autonomous.
name: region_cone
duration: 12.0             # s, as the translational trial (est)
X_WT:                      # the paper's target (sec. 5.2.1); the orientation held there
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [], frame: world }     # no rotation free; the region sets the translation
region:
  shape: cone
  apex: [0.621, 0.0, 0.648]  # m: 100 mm above the start (est)
  axis: [0.0, 0.0, -1.0]
  half_angle: 0.2618         # rad, 15 deg (est)
  margin: 0.001              # m
  start: inside
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.08, period: 10.0 }   # m, s (est)
servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }
