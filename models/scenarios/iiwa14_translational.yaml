# The translational experiment (paper sec. 5.2.1) on a KUKA LBR iiwa 14 from Drake's models
# (package://drake_models: online, or a local checkout named by DRAKE_MODELS). The iiwa has
# joint torque sensors and no wrist sensor: the wrench comes from ExternalWrenchObserver; its
# drive is torque-controlled, so the driver is Drake's InverseDynamicsController tracking the
# integrated velocity command.
name: iiwa14_translational
duration: 12.0
X_WT:                      # the flange pointing down, 0.6 m out, 0.4 m up; start 75 mm to -y
  translation: [0.6, -0.075, 0.4]
  rotation: !Rpy { deg: [180.0, 0.0, 180.0] }
robot:
  model: package://drake_models/iiwa_description/urdf/iiwa14_no_collision.urdf
  flange_frame: iiwa_link_ee_kuka   # the media flange, z out of it
  home_positions: [0.0, 0.6, 0.0, -1.4, 0.0, 1.1, 0.0]
  driver: inverse_dynamics
  wrench_source: observer
start_offset: [0.0, 0.0, 0.0]
tcp: flange
compensation: manual
controller: { c_U: 1.0, c_V: 0.0, k_d: 0.9, k_V: 5.0, manual_coupling: per_type }
fixture: { linear: [[0.0, 1.0, 0.0]], frame: world }
motion: { kind: linear, axis: [0.0, 1.0, 0.0], amplitude: 0.15, period: 10.0 }   # m, s (est)
