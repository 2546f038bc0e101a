# Calibration-grade lifting-cylinder test: 3000 spheres of 2.5 mm in a cylinder ~15
# particles across, filled as high as it is wide, lifted at 0.025 m/s (measured here: 30.9
# deg at 0.025 m/s against 32.4 at 0.0125, within the seed scatter of about 1.5 deg).
# About a minute on one core.
schema_version: 1
name: lifting-cylinder
engine: {executable: liggghts, timeout_s: 1800}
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
fidelity: {timestep_fraction: 0.2}
parameters:
  sliding_friction: {low: 0.2, high: 0.8}
  rolling_friction: {low: 0.05, high: 0.5}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 3000, fill_aspect: 1.0, lift_speed: 0.025}
    targets: {aor_deg: {value: 30.0, error: 1.5}}
output: runs/lifting-cylinder
