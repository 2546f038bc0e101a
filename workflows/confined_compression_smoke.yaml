# Confined compression for CI: a cylinder 10 diameters across, ~1000 particles settled,
# a piston pressed to 5 kPa at 0.02 m/s and pulled back; a few seconds on one core.
# Its final frame's largest overlap was 4.98 % of a radius (E = 5e6 Pa, measured), a hair
# under the 5 % of overlap_too_large: a stiffer piston load needs a stiffer material.
schema_version: 1
name: confined-compression-smoke
engine: {executable: liggghts, timeout_s: 300}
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
  youngs_modulus: {low: 5.0e6, high: 5.0e7}
experiments:
  - kind: confined_compression
    geometry: {diameter_diameters: 10, fill_aspect: 1.0, max_stress: 5000.0, piston_speed: 0.02}
output: runs/confined-compression-smoke
