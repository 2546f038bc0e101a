# GSMC example (chapter §1.9): sliding and rolling friction of 2.5 mm spheres from two
# tests whose isolines cross: the lifting-cylinder angle answers to both frictions, the
# rotating-drum dynamic angle mostly to sliding friction. A Sobol start of 8 parameter
# sets, then batches of 2 proposed by expected improvement, at most 16 sets (32 smoke
# runs). Measured here: see the closing note of issue 7; a few minutes on 2 cores.
#   demcal calibrate workflows/gsmc_example.yaml && demcal report runs/gsmc-example
# The targets were made by these decks themselves at sliding 0.5, rolling 0.15 (seed 1),
# so the answer is known: a check of the method, not of a material.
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
  sliding_friction: {low: 0.2, high: 0.8}
  rolling_friction: {low: 0.02, high: 0.3}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 21.8, error: 1.5}}
  - kind: rotating_drum
    geometry: {particles: 500, length: 0.035, froude: 9.0e-3, spin_up_revolutions: 0.15,
               measure_revolutions: 0.2, frames: 6}
    targets: {dynamic_aor_deg: {value: 45.1, error: 2.0}}
calibration: {method: gsmc, budget: 16, batch: 2, seed: 0}
executor: {kind: local, workers: 2}
output: runs/gsmc-example
