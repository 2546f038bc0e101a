# A 4x4 full-factorial sweep of the reduced lifting cylinder (the smoke deck: 500
# particles, ~7 s per run on one core): sliding x rolling friction, one seed each.
#   demcal sweep workflows/lifting_cylinder_sweep.yaml --out /tmp/lc-sweep
#   demcal status /tmp/lc-sweep ; demcal results /tmp/lc-sweep --format csv
schema_version: 1
name: lifting-cylinder-sweep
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
  sliding_friction: {low: 0.3, high: 0.7}
  rolling_friction: {low: 0.1, high: 0.4}
design: {kind: full_factorial, levels: {sliding_friction: 4, rolling_friction: 4}, repeats: 1}
executor: {kind: local}       # workers default to the number of cores; or kind: dask
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 30.0, error: 1.0}}
output: {dir: runs/lifting-cylinder-sweep, keep_dumps: final}
