# The full procedure of the chapter's Figure 1.6 for a gravel-like material, on the
# candidate calibration-grade decks (issue 18; bench/README.md, "Qualification"):
#   1. particle density from a filled container (bulk density),
#   2. particle-wall restitution from a drop test and 3. particle-wall friction from an
#      inclined wall (direct measurements: the lab value is the parameter),
#   4. sliding and rolling friction by GSMC against a periodic draw-down slab (lower
#      heap angle, upper shear angle), a 1000-sphere lifting cylinder and a funnel
#      (angles of repose), 2 engine seeds per set, at most 64 runs (~40 min on 2 cores).
#      The draw-down and the cylinder alone leave a ridge (both rise with either
#      friction; bench/README.md "Staged gravel"): the funnel's heap crosses it,
#   5. validation on a rotating drum that no stage used, its mean over 3 seeds.
# The targets are made by these decks at a documented truth, with engine seeds 101-105
# that no calibration run uses (bench/staged_gravel.py targets): each is given as its 5
# replicates, so its band is their 95 % Student-t half-width, at least the lab band
# (error_floor: 1 deg for angles, 1 % for bulk density). The truth:
#   density 2500 kg/m3, wall restitution 0.5, wall sliding friction 0.45,
#   sliding friction 0.55, rolling friction 0.25.
# Accepted warnings: the draw-down's 5 d slot and 7 d bed are the slab of the engine
# benchmarks (bench/README.md, "Slab"), qualified as they are.
# The draw-down's flow rate is not a target: through a 5 d slot it moves only 3.7 bands
# across the friction box (bench/README.md, "Qualification").
#   .venv/bin/python bench/staged_gravel.py targets --seeds 5      # remake the targets
#   demcal calibrate workflows/staged_gravel.yaml && demcal report runs/staged-gravel
#   .venv/bin/python bench/staged_gravel.py check runs/staged-gravel
schema_version: 1
name: staged-gravel
engine: {executable: liggghts, timeout_s: 1200}
material:
  radius: 0.0025              # m
  density: 2650               # kg/m3, stage 1 replaces it
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5       # the user's first guesses: stage 4 replaces both
  rolling_friction: 0.3
  rolling_model: epsd2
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
    targets:
      bulk_density_kg_m3:      # kg/m3; floor: the lab band, 1 %
        replicates: [1332.63, 1329.00, 1334.45, 1333.54, 1323.54]
        error_floor: 13.3
  - kind: drop_test
    name: wall_drop
    geometry: {target: wall}
    fidelity: {timestep_fraction: 0.05}   # resolve the impact in ~50 steps
    targets: {restitution: {value: 0.5047, error: 0.02}}   # the same at every seed
  - kind: inclined_wall
    targets: {wall_friction_coefficient: {value: 0.4499, error: 0.03}}   # the same at every seed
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
  - kind: funnel
    targets:
      aor_deg: {replicates: [23.68, 22.91, 23.60, 23.47, 23.99], error_floor: 1.0}
  - kind: rotating_drum
    geometry:
      particles: 500
      length: 0.035           # m, 7 d
      froude: 9.0e-3
      spin_up_revolutions: 0.15
      measure_revolutions: 0.2
      frames: 6
    fidelity: {timestep_fraction: 0.2}
    targets:
      dynamic_aor_deg:        # deg; floor: the lab band, 1 deg
        replicates: [45.19, 45.62, 43.20, 44.74, 44.42]
        error_floor: 1.0
stages:
  - {name: density, method: density, experiments: [density_box]}
  - {name: wall_restitution, method: direct, experiments: [wall_drop],
     assign: {wall_restitution: restitution}}
  - {name: wall_friction, method: direct, experiments: [inclined_wall],
     assign: {wall_sliding_friction: wall_friction_coefficient}}
  - {name: bulk_friction, method: gsmc, experiments: [draw_down, lifting_cylinder, funnel],
     parameters: [sliding_friction, rolling_friction],
     calibration: {budget: 64, batch: 2, repeats: 2}}
  - {name: validation, method: validate, experiments: [rotating_drum], repeats: 3}
executor: {kind: local, workers: 2}
output: runs/staged-gravel
