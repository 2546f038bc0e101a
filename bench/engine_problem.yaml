# The engine problem of the calibration benchmarks (bench/engine_forward.py): sliding and
# rolling friction of 2.5 mm spheres from a rotating drum and a periodic draw-down slab.
# Chosen to be sensitive to both parameters, measured on the box corners with 2 seeds
# (bench/README.md, "The engine problem"): the draw-down's upper shear angle rises with
# sliding friction by 4 deg at rolling 0.05 and 9.5 deg at rolling 0.4, and with rolling
# friction by 12-17 deg; the drum's dynamic angle answers to rolling friction (+8 deg)
# more than to sliding (+1-2 deg). The slab is periodic in depth: walls would add ~5 deg
# of wall friction to its shear angle (bench/slab.py). The flow rate is left out: it is
# flat over the box (0.22-0.27 kg/s) against a seed scatter of 0.015 kg/s.
# The targets below are placeholders: the benchmark makes its own at a hidden truth with
# engine seeds no calibration run uses (engine_forward.py targets).
schema_version: 1
name: engine-problem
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
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.1
fidelity: {timestep_fraction: 0.2}
parameters:
  sliding_friction: {low: 0.3, high: 0.8}
  rolling_friction: {low: 0.05, high: 0.4}
experiments:
  - kind: rotating_drum
    geometry: {particles: 500, length: 0.035, froude: 9.0e-3, spin_up_revolutions: 0.15,
               measure_revolutions: 0.2, frames: 6}
    targets: {dynamic_aor_deg: {value: 40.0, error: 1.5}}
  - kind: draw_down
    geometry: {width: 0.14, depth: 0.04, opening_width: 0.025, fill_height: 0.035,
               lower_height: 0.06}
    fidelity: {periodic_depth: true}
    targets:
      aor_lower_deg: {value: 28.0, error: 2.0}
      shear_angle_upper_deg: {value: 30.0, error: 2.5}
executor: {kind: local, workers: 2}
output: runs/engine-problem
