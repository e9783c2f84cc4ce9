# Beyond the paper (vfdrake studies' curved-path trial): a path fixture along a planar arc,
# a quarter circle of 100 mm radius (157 mm long) in the horizontal plane through the
# translational set-up's target, the hand pushing along it (motion kind path: 120 mm of arc
# out and back in 10 s). The target is the arc's closest point to the TCP, the preferred
# translation its tangent; the orientation is held at X_WT's. `vfdrake studies` runs it with
# none, manual and autonomous; this file runs autonomous.
name: path_arc
duration: 12.0             # s, as the translational trial (est)
X_WT:                      # the arc's start: the paper's target (sec. 5.2.1)
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: autonomous
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [], frame: world }     # no rotation free; the path sets the translation
path:
  waypoints:               # m: centre [0.521, 0, 0.548], radius 0.1, every 15 deg
    - [0.621, 0.0, 0.548]
    - [0.61759, 0.02588, 0.548]
    - [0.6076, 0.05, 0.548]
    - [0.59171, 0.07071, 0.548]
    - [0.571, 0.0866, 0.548]
    - [0.54688, 0.09659, 0.548]
    - [0.521, 0.1, 0.548]
  ends: stop
motion: { kind: path, amplitude: 0.12, period: 10.0 }   # m of arc, s (est)
servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }
