# Direct shear for CI: three cells 8 diameters wide and high (~600 particles each),
# consolidated under 1, 2 and 3 kPa and sheared by 15 % of the width at 0.05 m/s.
# Accepted warnings: width and height 8 d across (< 10). Three cells of ~600 particles keep
# CI at seconds; at this size the friction angle scatters 36-50 deg between seeds (issue
# 18), so this deck checks the physics of the test, not a calibration. Accepted too:
# overlap_too_large (16.2 % of a radius under the 3 kPa lid at E = 5e6 Pa, measured): the
# tests check the yield locus's shape, not its values, and a stiffness that clears 5 %
# (overlap ~ E^(-2/3): 3.5 % at 5e7 Pa) costs 3.2x the steps of every CI run here.
schema_version: 1
name: direct-shear-smoke
engine: {executable: liggghts, timeout_s: 600}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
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
  - kind: direct_shear
    geometry:
      width_diameters: 8
      height_diameters: 8
      normal_stresses: [1000.0, 2000.0, 3000.0]
      shear_speed: 0.05
output: runs/direct-shear-smoke
