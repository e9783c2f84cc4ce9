# Manual compensation (eq. 15) on the translational fixture of section 5.2.1: mean error
# against k_d and against the F/T noise level (a scale factor on the mini45's per-axis
# noise, 1 = the sheet's figures), three seeds each. 10 s of the 12 s trial (the hand's
# 10 s out-and-back once). Run: vfdrake sweep kd_noise --out kd_noise
scenario: ../scenarios/translational.yaml
fixed: { duration: 10.0 }
seeds: [0, 1, 2]
options: { compensation: [manual] }
grid:
  controller.k_d: [0.0, 0.3, 0.6, 0.9]
  sensor.noise_std*: [0.0, 1.0, 4.0]
metrics: [mean_position_error_mm, mean_orientation_error_deg, max_position_error_mm]
