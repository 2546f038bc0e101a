# Penetration for CI: a bed 12 diameters across and ~8 high (~1000 particles), a rod 3
# diameters thick with a 60 deg cone pushed 5 diameters deep at 0.05 m/s. Young's modulus
# 2e7 Pa: at 5e6 the particles under the tip overlapped by 8.7 % of a radius, over the 5 %
# of demcal's own overlap_too_large. Accepted warnings: bed height 8.4 d and rod 3 d across
# (< 10): a penetrometer a few grains thick is the test's scale effect (chapter Table 1.2:
# "scale variant due to the ratio of the tip to particle size"), kept small for CI.
schema_version: 1
name: penetration-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 2.0e7       # Pa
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
