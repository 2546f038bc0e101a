# Reduced bulk-density deck for CI and quick checks: a 10 x 10 x 10 diameter box,
# ~1400 particles poured, struck off and weighed, a few seconds on one core.
schema_version: 1
name: bulk-density-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.3
  rolling_friction: 0.05
  rolling_model: epsd2
  restitution: 0.5
  wall_sliding_friction: 0.3
  wall_rolling_friction: 0.05
fidelity: {timestep_fraction: 0.2}
parameters:
  density: {low: 1500.0, high: 3500.0}
experiments:
  - kind: bulk_density
    geometry: {width_diameters: 10, height_diameters: 10, overfill: 1.25}
    targets: {bulk_density_kg_m3: {value: 1500.0, error: 15.0}}
output: runs/bulk-density-smoke
