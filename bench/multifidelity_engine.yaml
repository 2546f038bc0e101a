# The engine benchmark of multi-fidelity GSMC (issue 17; bench/multifidelity_engine.py runs
# it). Sliding and rolling friction of 2.5 mm gravel spheres from a periodic draw-down slab
# (a sliding-friction test: its upper shear angle) and a 1000-sphere lifting cylinder,
# the calibration-grade candidates of workflows/staged_gravel.yaml, whose targets are
# reused here: made by these decks at the truth (sliding 0.55, rolling 0.25, density
# 2500 kg/m3, wall restitution 0.5, wall friction 0.45) on engine seeds 101-105, which no
# calibration run uses. The cheap rung is a slab half as deep (4 d), at the largest safe
# time step and a looser settle (1.3e7 particle-steps a run against 4.3e7), and a
# 300-sphere cylinder lifted twice as fast (9.9e6 against 7.9e7): a set costs 1/5.2 of a
# faithful one. The single-fidelity baseline is this file without the cheap rung
# (the script drops it).
schema_version: 1
name: multifidelity-engine
engine: {executable: liggghts, timeout_s: 1200}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.55
  rolling_friction: 0.25
  rolling_model: epsd2
  restitution: 0.5
  wall_restitution: 0.5
  wall_sliding_friction: 0.45
  wall_rolling_friction: 0.3
parameters:
  sliding_friction: {low: 0.2, high: 0.9}
  rolling_friction: {low: 0.05, high: 0.5}
experiments:
  - kind: draw_down
    geometry:
      width: 0.14             # m, 28 d
      depth: 0.04             # m, 8 d: a periodic slice
      opening_width: 0.025    # m, 5 d
      fill_height: 0.035      # m, 7 d
      lower_height: 0.06      # m, 12 d
    fidelity: {timestep_fraction: 0.25, settle_velocity: 0.01, periodic_depth: true}
    targets:                 # deg; floor: the lab band, 1 deg
      aor_lower_deg: {replicates: [29.20, 29.65, 31.22, 30.92, 28.59], error_floor: 1.0}
      shear_angle_upper_deg:
        replicates: [39.61, 37.60, 35.68, 40.61, 37.64]
        error_floor: 1.0
  - kind: lifting_cylinder
    geometry: {particles: 1000, fill_aspect: 0.6, lift_speed: 0.0125}
    fidelity: {timestep_fraction: 0.2}
    targets:
      aor_deg: {replicates: [31.95, 30.84, 32.56, 30.22, 30.86], error_floor: 1.0}
calibration:
  method: gsmc
  batch: 2
  budget: 32
  budget_cost: 32             # in runs of the faithful rung
  fidelities:
    - name: cheap
      overrides:
        experiments.0.geometry.depth: 0.02
        experiments.0.fidelity.timestep_fraction: 0.35
        experiments.0.fidelity.settle_velocity: 0.02
        experiments.1.geometry.particles: 300
        experiments.1.geometry.lift_speed: 0.025
    - {name: faithful, overrides: {}}
executor: {kind: local, workers: 2}
output: runs/multifidelity-engine
