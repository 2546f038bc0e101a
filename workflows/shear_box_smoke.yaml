# Reduced shear box (ledge) deck for CI and quick checks: a thin slab (6 particle diameters
# deep between frictional front and back walls, an accepted reduced deck, see the
# template, hence the accepted warning on its depth), 14 d long, a 10 d bed: ~960
# particles, a few seconds on one core.
schema_version: 1
name: shear-box-smoke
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
  - kind: shear_box
    geometry:
      length: 0.07            # m, 14 d
      depth: 0.03             # m, 6 d: thin slab
      fill_height: 0.05       # m, 10 d
output: runs/shear-box-smoke
