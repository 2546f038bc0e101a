# Reduced lifting-cylinder deck for CI and quick checks: 500 particles, ~7 s on one core.
# A low, wide fill (fill_aspect 0.6) keeps the cylinder ~10 particles across: 9.7 d, so
# `demcal check` warns "only 9.7 particle diameters across". Accepted: the smoke tests and
# the seed-spread, fidelity and qualification benchmarks run this exact deck, and their
# recorded numbers would change with it; demo.yaml fills lower (0.5, 10.3 d) and clears it.
schema_version: 1
name: lifting-cylinder-smoke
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
fidelity: {timestep_fraction: 0.2}
parameters:
  rolling_friction: {low: 0.0, high: 0.5}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 30.0, error: 1.0}}
output: runs/lifting-cylinder-smoke
