# Autonomous compensation (eq. 18) on the translational fixture of section 5.2.1: mean error
# against k_V (1/s; the paper's 5) and the F/T noise level (scale factor on the mini45's
# per-axis noise), three seeds each, 10 s of the trial.
# Run: vfdrake sweep models/sweeps/kv_noise.yaml --out kv_noise
scenario: ../scenarios/translational.yaml
fixed: { duration: 10.0 }
seeds: [0, 1, 2]
options: { compensation: [autonomous] }
grid:
  controller.k_V: [1.0, 2.0, 5.0, 10.0]
  sensor.noise_std*: [0.0, 1.0, 4.0]
metrics: [mean_position_error_mm, mean_orientation_error_deg, max_position_error_mm]
