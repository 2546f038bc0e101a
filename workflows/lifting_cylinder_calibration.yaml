# Candidate calibration grade of the lifting cylinder (issue 18), as qualified by
#   demcal qualify workflows/lifting_cylinder_calibration.yaml --workers 1 --out runs/qualify
# (bench/README.md, "Qualification", has the measured table and the verdict). 1000
# spheres of 2.5 mm, filled low and wide (fill_aspect 0.6: ~13 particles across), lifted
# at 0.0125 m/s, half the smoke deck's speed (the angle had not converged at 0.025 m/s;
# a lab protocol's lift speed is a test condition: set geometry.lift_speed to it).
# The box is the gravel workflow's friction range (workflows/staged_gravel.yaml).
# MEASURED, DOES NOT QUALIFY at the +-1 deg band (5 seeds): seed std 0.58 deg at the low
# friction corner and 1.19 at the high one (half a band is 0.5), and at the high corner
# 2000 particles read 3.4 +- 0.6 deg higher (not converged in particles). It answers to
# the friction (12 bands across the box). ~7.9e7 particle-steps a run. The stiffness and
# time-step rungs are not measured yet (rerun the command above to add them).
schema_version: 1
name: lifting-cylinder-calibration
engine: {executable: liggghts, timeout_s: 1200}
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
  sliding_friction: {low: 0.2, high: 0.9}
  rolling_friction: {low: 0.05, high: 0.5}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 1000, fill_aspect: 0.6, lift_speed: 0.0125}
    targets: {aor_deg: {value: 30.0, error: 1.0}}
output: runs/lifting-cylinder-calibration
