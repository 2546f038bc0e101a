# Reduced discharge deck for CI and quick checks: a 12 d square bin with an 8 d bed
# (~1300 particles) emptied through an 8 d orifice, a few seconds on one core.
# Accepted warnings: fill height and orifice 8 d across (< 10), to keep the bin small;
# bench/beverloo.py runs the wider orifices a flow-rate calibration needs.
schema_version: 1
name: discharge-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.3
  rolling_model: epsd2
  restitution: 0.5
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.3
fidelity: {timestep_fraction: 0.25, settle_velocity: 0.01}
parameters:
  rolling_friction: {low: 0.0, high: 0.5}
experiments:
  - kind: discharge
    geometry:
      bin_width: 0.06         # m, 12 d
      fill_height: 0.04       # m, 8 d
      orifice_diameter: 0.04  # m, 8 d
output: runs/discharge-smoke
