# Four short variants (2 s each, the hand grasps at 0.5 s) to try a cluster or the command:
# vfdrake sweep models/sweeps/smoke.yaml --dask tcp://SCHEDULER:8786 --out smoke
scenario: ../scenarios/translational.yaml
fixed: { duration: 2.0 }
seeds: [0, 1]
options: { compensation: [none, autonomous] }
metrics: [mean_position_error_mm, mean_orientation_error_deg]
