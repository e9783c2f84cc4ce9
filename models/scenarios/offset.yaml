# The paper's section 6 proposal, not one of its experiments: the hybrid switch (manual
# compensation far from the fixture, autonomous near it). The section 5.1 set-up (fixture
# along world y, the hand moving along it), started 20 mm off the fixture along z: beyond
# the hybrid's switch to manual (hybrid_manual_above 1 = 10 mm at manual_error_length
# 10 mm), so the hybrid starts in manual and hands over to autonomous below 5 mm.
# `vfdrake reproduce` runs it with manual, autonomous and hybrid; this file runs hybrid.
name: offset
duration: 6.0              # as the k_d sweep (est)
X_WT:                      # paper (sec. 5.1): p_TAR = [621, 0, 548] mm, rpy = [-90, 0, -90] deg
  translation: [0.621, 0.0, 0.548]
  rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }
start_offset: [0.0, 0.0, 0.02]    # 20 mm (est: twice the switch threshold)
tcp: flange
compensation: hybrid
# manual_coupling per_type as in the other scenarios (docs/fidelity.md); k_d 0.9 and k_V 5
# the paper's; the hybrid thresholds the AdmittanceParams defaults (est).
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
# The servo as in the other scenarios (docs/fidelity.md): the leak chosen on Table I's none.
servo: { integral_leak_time_constant: 3.0, coulomb_friction_fraction: 0.04 }
