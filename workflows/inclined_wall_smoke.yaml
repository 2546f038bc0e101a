# Inclined wall for CI: one non-rotating 5 mm particle on the wall, gravity turned at
# 5 deg/s until it slides; wall friction 0.4 -> atan(0.4) = 21.8 deg. Under a second.
schema_version: 1
name: inclined-wall-smoke
engine: {executable: liggghts, timeout_s: 120}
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
  wall_sliding_friction: 0.4
  wall_rolling_friction: 0.3
fidelity: {timestep_fraction: 0.2}
parameters:
  wall_sliding_friction: {low: 0.1, high: 1.0}
experiments:
  - kind: inclined_wall
    geometry: {tilt_rate_deg_s: 5.0, start_tilt_deg: 0.0}
    targets: {wall_friction_angle_deg: {value: 21.8, error: 0.5}}
output: runs/inclined-wall-smoke
