# Multi-fidelity GSMC at smoke size (issue 17): the rolling friction of 2.5 mm spheres
# from the lifting cylinder's angle of repose, answered for the 500-sphere deck (the
# last rung) while most runs are made on a 300-sphere deck (the first rung). Each rung's
# cost per run is measured from its engine logs (particle-steps), so the calibrator
# knows how much cheaper the small deck is; the report's fidelity_levels.png shows both
# rungs' surfaces, their difference and the learned scale, and the answer's error
# against the cost spent. CI runs this exact workflow (tests/smoke/test_multifidelity.py).
# The target was made by the 500-sphere deck at rolling friction 0.25, engine seeds 101
# (no calibration run uses it), 102 and 103: 24.7, 28.8, 25.0 deg (sd 2.3: one smoke run
# is a draw), so the target is their mean, 26.1 +- 2 deg.
# At this size both rungs are smoke decks; for a real calibration the last rung is a
# calibration-grade deck (workflows/lifting_cylinder_calibration.yaml).
#   demcal calibrate workflows/multifidelity_example.yaml && demcal report runs/multifidelity-example
schema_version: 1
name: multifidelity-example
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
  rolling_friction: {low: 0.05, high: 0.45}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 26.1, error: 2.0}}
calibration:
  method: gsmc
  batch: 2
  initial: 4                  # the 300-sphere start; 2 of its sets also run at 500
  budget_cost: 6              # in runs of the 500-sphere deck (the start costs ~4.4)
  fidelities:
    - {name: particles_300, overrides: {experiment.geometry.particles: 300}}
    - {name: particles_500, overrides: {experiment.geometry.particles: 500}}
executor: {kind: local, workers: 2}
output: runs/multifidelity-example
