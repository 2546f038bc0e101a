# Calibration-grade candidate of the direct shear test (issue 18), as qualified by
#   demcal qualify workflows/direct_shear.yaml --workers 1 --knobs particles --out runs/qualify
# (bench/README.md, "Grades of every experiment", has the measured table; the 7 d and 10 d
# rows there are this file with experiments.0.geometry.width_diameters 7 / 10 and a 10 mm
# travel). Three cells 14 diameters wide and 6 tall (~1100-1300 spheres of 2.5 mm a cell
# after the strike-off) under 1, 2 and 3 kPa, sheared 10 mm at 0.05 m/s.
# MEASURED, DOES NOT QUALIFY at the +-1.5 deg band (5 seeds a corner of the gravel box,
# sliding/rolling 0.2/0.05 and 0.9/0.5): internal friction angle 29.8 +- 0.66 and
# 49.9 +- 1.24 deg (seed std; half a band is 0.75), residual 27.4 +- 1.07 and 47.1 +- 1.88,
# 20 deg (13 bands) across the box. The larger error is the cell's width: the angle fell
# 2.7-4 deg at each step 7 -> 10 -> 14 d and 1.6 +- 0.9 more at 20 d (high corner), so
# this deck reads several degrees above a wide lab box (about +-3.5-5 deg met); use it
# for trends and ranking, not for absolute angles. ~2.6e8 particle-steps
# (~190 s on a shared core) a run. Stiffness and time-step rungs not measured at 14 d.
#
# What each choice buys against direct_shear_smoke.yaml (three 8 d x 8 d cells, E 5e6):
# - Flat cells, 6 d tall (3 d a half). The upper half is fixed, so its walls' friction
#   carries part of the lid load and adds to it as the sample dilates: in the 8 d x 8 d
#   cell the plane's normal stress rose to 1.5-2.7x the lid's during the shear, here to
#   1.3-1.65x. Upper-wall area over the plane's area: 2.0 there, 0.86 here (a 60 mm ASTM
#   D3080 box with a 25 mm specimen: 0.83).
# - 14 d wide: the widest measured; 7 and 10 d read 7.6 and 3.6 deg (low corner) higher.
# - Young's modulus 1e8 Pa (20x the smoke deck, 4.5x the steps): the overlap scales
#   ~ E^(-2/3), and from 5e6 to 2e7 Pa the angle rose 1.8 (low) and 5.3 deg (high), so the
#   soft deck measured its softness.
# - A 10 mm travel (4 diameters): at 1e8 Pa the mobilised friction peaks at 2-4 mm; the
#   residual is the mean state over the last third.
# The estimator and the strike-off are the experiment's (orchestrator/measures/shear.py,
# orchestrator/experiments/direct_shear.py): the peak is the stress state of largest
# tau / sigma and the yield locus of cohesionless contacts goes through the origin.
# The box is the gravel workflow's friction range (workflows/staged_gravel.yaml).
# Accepted warnings: height 6 d across (< 10): a direct-shear specimen is thin, and a
# taller one loads the plane through the upper walls. overlap_too_large at the high
# corner (6-9 % of a radius, in the few contacts at the fixed upper wall's bottom edge;
# 99 % of contacts under 4.3 %; 3.4 % at the low corner): clearing it would take ~2.5e8 Pa
# and 1.6x the steps, and the width error is an order larger.
schema_version: 1
name: direct-shear-calibration
engine: {executable: liggghts, timeout_s: 2400}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 1.0e8       # Pa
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
  sliding_friction: {low: 0.2, high: 0.9}
  rolling_friction: {low: 0.05, high: 0.5}
experiments:
  - kind: direct_shear
    geometry:
      width_diameters: 14
      height_diameters: 6
      normal_stresses: [1000.0, 2000.0, 3000.0]
      shear_speed: 0.05
      shear_fraction: 0.142857
    # an example target: put the lab's angle and its band here
    targets: {internal_friction_angle_deg: {value: 40.0, error: 1.5}}
output: runs/direct-shear-calibration
