# Reduced lifting-cylinder deck with tri_pyramid clumps (issue 10, chapter §1.5.1.3):
# three spheres in a pyramid without rolling resistance (rolling friction defaults to 0
# for clumps). 200 clumps = 600 spheres; ~10 s on one free core. Accepted warning: the
# cylinder is 5.9 sphere diameters across (200 clumps, each ~1.7 spheres wide); the deck
# compares clumps with spheres at equal cost (bench/shapes.py), not a calibration.
schema_version: 1
name: tri-pyramid-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  shape: tri_pyramid          # spheres of the radius below, neighbours overlapping by half
  overlap: 0.5
  radius: 0.0025              # m, radius of each sphere of a clump
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  restitution: 0.5
  wall_sliding_friction: 0.5
fidelity: {timestep_fraction: 0.2}
parameters:
  sliding_friction: {low: 0.2, high: 0.8}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 200, fill_aspect: 0.6, lift_speed: 0.05}
output: runs/tri-pyramid-smoke
