# Candidate calibration grade of the draw-down test (issue 18), as qualified by
#   demcal qualify workflows/draw_down_calibration.yaml --workers 1 --out runs/qualify
# (bench/README.md, "Qualification", has the measured table and the verdict). The smoke
# rig (28 d wide, 5 d slot, 7 d bed over a 12 d lower box, 8 d deep, ~1800 spheres) with
# a periodic depth: no front and back walls, so the shear angle carries no wall friction
# (bench/README.md, "Slab": walls add ~5 deg at the same cost). The box is the gravel
# workflow's friction range (workflows/staged_gravel.yaml).
# MEASURED, DOES NOT QUALIFY (5 seeds): seed std of the shear angle 1.16 / 2.45 deg and of
# the lower ridge 0.43 / 2.02 deg (low / high friction; half a band is 0.5), flow rate
# 5 % / 9 % (half a band 1.5 %), and the rate moves only 3.7 bands across the box. A slab
# twice as deep (16 d) agrees within the seeds (unresolved) on the angles, and one of its
# five seeds arched at the high corner. ~4.3e7 particle-steps a run. Stiffness and time
# step rungs not measured yet (rerun the command above).
schema_version: 1
name: draw-down-calibration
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
fidelity: {timestep_fraction: 0.25, settle_velocity: 0.01, periodic_depth: true}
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
output: runs/draw-down-calibration
