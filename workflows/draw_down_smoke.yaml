# Reduced draw-down deck for CI and quick checks: a thin slab (8 particle diameters deep
# between frictional front and back walls, an accepted reduced deck, see the template),
# 28 d wide with a 5 d slot, a 7 d bed over a 12 d lower box: ~1800 particles, ~12 s on one
# core. A smaller or thinner rig leaves a lower-box heap too small to show rolling friction
# above the seed-to-seed scatter (measured: a 6 d deep slab reversed the order for 1 of 3
# seeds; this one raised the lower angle by 3.2, 4.1 and 6.6 deg from rolling 0.1 to 0.4).
# Accepted warnings: depth 8 d, slot 5 d and bed 7 d across (< 10), for the reasons above;
# a calibration uses a periodic depth (workflows/draw_down_calibration.yaml).
schema_version: 1
name: draw-down-smoke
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
  - kind: draw_down
    geometry:
      width: 0.14             # m, 28 d
      depth: 0.04             # m, 8 d: thin slab
      opening_width: 0.025    # m, 5 d
      fill_height: 0.035      # m, 7 d
      lower_height: 0.06      # m, 12 d
output: runs/draw-down-smoke
