# The full procedure of the chapter's Figure 1.6 for a gravel-like material, at
# calibration fidelity (a documented long run, not run in CI: the smoke version of the
# same stages is workflows/staged_smoke.yaml, which CI runs).
#   1. particle density from a filled container (bulk density 1550 +- 20 kg/m3),
#   2. particle-wall restitution from a drop test and 3. particle-wall friction from an
#      inclined wall (direct measurements: the lab value is the parameter),
#   4. sliding and rolling friction by GSMC against a draw-down test (lower heap angle,
#      upper shear angle, flow rate) and the lifting cylinder (angle of repose),
#   5. validation on a funnel test that no stage used.
# The lab values below are illustrative. Cost here: ~1 min per lifting cylinder (3000
# spheres), ~5 min per default draw-down (~10 000 spheres), so stage 4 (24 sets, 2 workers)
# takes about 2-3 hours on 2 cores; the other stages a few minutes.
#   demcal calibrate workflows/staged_gravel.yaml && demcal report runs/staged-gravel
schema_version: 1
name: staged-gravel
engine: {executable: liggghts, timeout_s: 7200}
material:
  radius: 0.0025              # m
  density: 2650               # kg/m3, stage 1 replaces it
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.3
  restitution: 0.5
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.3
parameters:
  density: {low: 1800, high: 3500}
  sliding_friction: {low: 0.2, high: 0.9}
  rolling_friction: {low: 0.05, high: 0.5}
experiments:
  - kind: bulk_density
    name: density_box
    targets: {bulk_density_kg_m3: {value: 1550.0, error: 20.0}}
  - kind: drop_test
    name: wall_drop
    geometry: {target: wall}
    fidelity: {timestep_fraction: 0.05}
    targets: {restitution: {value: 0.42, error: 0.03}}
  - kind: inclined_wall
    targets: {wall_friction_coefficient: {value: 0.45, error: 0.03}}
  - kind: draw_down
    targets:
      aor_lower_deg: {value: 33.0, error: 1.5}
      shear_angle_upper_deg: {value: 52.0, error: 2.0}
      mass_flow_rate_kg_s: {value: 1.2, error: 0.1}
  - kind: lifting_cylinder
    geometry: {particles: 3000, fill_aspect: 1.0, lift_speed: 0.025}
    targets: {aor_deg: {value: 31.0, error: 1.5}}
  - kind: funnel
    targets: {aor_deg: {value: 27.0, error: 2.0}}
stages:
  - {name: density, method: density, experiments: [density_box]}
  - {name: wall_restitution, method: direct, experiments: [wall_drop],
     assign: {wall_restitution: restitution}}
  - {name: wall_friction, method: direct, experiments: [inclined_wall],
     assign: {wall_sliding_friction: wall_friction_coefficient}}
  - {name: bulk_friction, method: gsmc, experiments: [draw_down, lifting_cylinder],
     parameters: [sliding_friction, rolling_friction],
     calibration: {budget: 24, batch: 2, repeats: 1}}
  - {name: validation, method: validate, experiments: [funnel]}
executor: {kind: local, workers: 2}
output: runs/staged-gravel
