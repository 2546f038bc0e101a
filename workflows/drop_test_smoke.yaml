# Drop test for CI: one 5 mm particle dropped 5 cm onto the floor (impact ~1 m/s), the
# time step at 0.05 of the Rayleigh time so the impact spans ~50 steps; well under 1 s.
schema_version: 1
name: drop-test-smoke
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
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.3
  wall_restitution: 0.5
fidelity: {timestep_fraction: 0.05}
parameters:
  wall_restitution: {low: 0.1, high: 0.95}
experiments:
  - kind: drop_test
    name: particle_wall
    geometry: {target: wall}
    targets: {restitution: {value: 0.5, error: 0.02}}
  - kind: drop_test
    name: particle_particle
    geometry: {target: particle}
output: runs/drop-test-smoke
