# The whole procedure of the chapter's Figure 1.6 at smoke fidelity: particle density
# from a bulk-density test, particle-wall restitution from a drop test and particle-wall
# friction from an inclined wall (direct measurements), rolling friction from a
# lifting-cylinder factorial, then validation on a funnel test that no stage used.
# Accepted warnings: the lifting cylinder (9.7 d) and the funnel outlet (7 d) are the
# smoke decks' own (see lifting_cylinder_smoke.yaml and funnel_smoke.yaml).
schema_version: 1
name: staged-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3, the density stage replaces it
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.3
  restitution: 0.5
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.3
parameters:
  density: {low: 1500, high: 3500}
  rolling_friction: {low: 0.05, high: 0.45}
experiments:
  - kind: bulk_density
    name: density_box
    geometry: {width_diameters: 10, height_diameters: 10, overfill: 1.25}
    targets: {bulk_density_kg_m3: {value: 1500.0, error: 30.0}}
  - kind: drop_test
    name: wall_drop
    geometry: {target: wall}
    fidelity: {timestep_fraction: 0.05}   # resolve the impact in ~50 steps
    targets: {restitution: {value: 0.45, error: 0.03}}
  - kind: inclined_wall
    targets: {wall_friction_coefficient: {value: 0.4, error: 0.03}}
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 26.0, error: 1.5}}
  - kind: funnel
    geometry: {particles: 1000, outlet_diameter: 0.035}
    targets: {aor_deg: {value: 22.0, error: 3.0}}
stages:
  - {name: density, method: density, experiments: [density_box]}
  - {name: wall_restitution, method: direct, experiments: [wall_drop],
     assign: {wall_restitution: restitution}}
  - {name: wall_friction, method: direct, experiments: [inclined_wall],
     assign: {wall_sliding_friction: wall_friction_coefficient}}
  - {name: bulk_friction, method: factorial, experiments: [lifting_cylinder],
     parameters: [rolling_friction], calibration: {levels: 4, repeats: 2}}
  - {name: validation, method: validate, experiments: [funnel]}
output: runs/staged-smoke
