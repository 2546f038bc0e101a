# Direct shear for CI: three cells 8 diameters wide and high (793 particles poured into
# each, struck off at the height), consolidated under 1, 2 and 3 kPa and sheared by 15 % of
# the width at 0.05 m/s.
# Accepted warnings: width and height 8 d across (< 10). Three small cells keep CI at
# seconds; this deck checks the physics of the test, not a calibration: its friction
# angle scattered 0.9-2.9 deg between seeds (5 seeds a corner, before the strike-off),
# and the angle of so narrow a cell is several degrees high (bench/README.md, "Grades of
# every experiment"; the calibration grade is workflows/direct_shear.yaml). Accepted too:
# overlap_too_large (7-30 % of a radius at E = 5e6 Pa, measured): the tests check the
# yield locus's shape, not its values, and a stiffness that clears 5 % (~1e8 Pa) costs
# 4.5x the steps of every CI run here.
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
