# Reduced cone (hourglass) deck for CI and quick checks: a 16-diameter cylinder with an
# 8-diameter orifice, filled 7 diameters deep (about 1610 particles); the orifice and the
# fill are below the 10 particles across recommended, hence two warnings, accepted to keep
# CI at seconds. A 6-diameter orifice arched. The wall is smoother than the particles (a perspex cylinder): with
# wall friction 0.5 and wall rolling 0.3 the crater is steeper (40-51 deg) and answers
# less to the particles' rolling friction.
schema_version: 1
name: cone-smoke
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
  wall_sliding_friction: 0.3
  wall_rolling_friction: 0.1
fidelity: {timestep_fraction: 0.2}
parameters:
  rolling_friction: {low: 0.0, high: 0.5}
experiments:
  - kind: cone
    geometry:
      diameter: 0.08          # m, 16 particle diameters
      orifice_diameter: 0.04  # m, 8 particle diameters
      fill_height: 0.035      # m
    targets: {drained_aor_deg: {value: 35.0, error: 1.0}}
output: runs/cone-smoke
