# Penetration for CI: a bed 12 diameters across and ~8 high (~1000 particles), a rod 3
# diameters thick with a 60 deg cone pushed 5 diameters deep at 0.05 m/s.
schema_version: 1
name: penetration-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.1
  rolling_model: epsd2
  restitution: 0.5
  wall_sliding_friction: 0.3
  wall_rolling_friction: 0.1
fidelity: {timestep_fraction: 0.2}
parameters:
  sliding_friction: {low: 0.1, high: 0.9}
experiments:
  - kind: penetration
    geometry: {diameter_diameters: 12, fill_aspect: 0.7, rod_diameters: 3, depth_fraction: 0.6}
output: runs/penetration-smoke
