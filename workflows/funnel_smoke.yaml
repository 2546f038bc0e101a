# Reduced funnel deck for CI and quick checks: 1000 particles through a 7-diameter outlet
# (below the 10 recommended, hence a warning, accepted to keep CI at seconds) 2 outlet
# diameters above the floor. Fewer
# particles pour no heap: 500 spread into a 3-layer pancake (8 deg), 700 give 10-12 deg
# whatever the rolling friction. With 1000, rolling friction 0.1 gives 14.4-14.6 deg and
# 0.4 gives 22.3-23.2 deg over two seeds (sliding 0.5).
schema_version: 1
name: funnel-smoke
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
  - kind: funnel
    geometry:
      particles: 1000
      outlet_diameter: 0.035  # m, 7 particle diameters
    targets: {aor_deg: {value: 20.0, error: 1.0}}
output: runs/funnel-smoke
