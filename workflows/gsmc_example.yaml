# GSMC example (chapter §1.9): sliding and rolling friction of 2.5 mm spheres from
# two tests and four measures: the lifting-cylinder angle, and the draw-down test's
# lower-box heap angle, upper-box shear angle and mass flow rate (Roessler et al. 2019).
# A Sobol start of 8 parameter sets, then
# batches of 2 proposed by expected improvement, at most 16 sets (32 smoke runs).
# The targets were made by these decks themselves at sliding 0.5, rolling 0.2 (seed 1),
# so the answer is known: a check of the method, not of a material. Each set runs a
# 500-sphere lifting cylinder (~6 s) and an ~1800-sphere draw-down slab (~15 s).
#   demcal calibrate workflows/gsmc_example.yaml && demcal report runs/gsmc-example
schema_version: 1
name: gsmc-example
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.1
  restitution: 0.5
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.3
parameters:
  sliding_friction: {low: 0.3, high: 0.8}
  rolling_friction: {low: 0.05, high: 0.4}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 23.3, error: 1.5}}
  - kind: draw_down
    geometry: {width: 0.14, depth: 0.04, opening_width: 0.025, fill_height: 0.035,
               lower_height: 0.06}
    targets:
      aor_lower_deg: {value: 30.8, error: 2.0}
      shear_angle_upper_deg: {value: 43.8, error: 2.5}
      mass_flow_rate_kg_s: {value: 0.280, error: 0.02}
calibration: {method: gsmc, budget: 16, batch: 2, seed: 0, widen: 1.0}
executor: {kind: local, workers: 2}
output: runs/gsmc-example
