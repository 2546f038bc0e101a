# An explicit fidelity ladder for `demcal fidelity` (issue 8): the lifting-cylinder smoke
# deck against twice the particles and half the lift speed, each knob with its own most
# faithful rung. ~10 runs of 4-40 s with the default 5 seeds:
#   demcal fidelity workflows/lifting_cylinder_fidelity.yaml --apply /tmp/lc_applied.yaml
# Without the fidelity_ladder block the default ladders of orchestrator/fidelity.py run.
schema_version: 1
name: lifting-cylinder-fidelity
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
fidelity: {timestep_fraction: 0.2}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 500, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 30.0, error: 1.0}}
fidelity_ladder:
  seeds: 5
  rungs:
    - {name: particles=500, knob: particles, overrides: {experiment.geometry.particles: 500}}
    - {name: particles=1000, knob: particles, overrides: {experiment.geometry.particles: 1000}}
    - {name: lift=0.025, knob: lift_speed, overrides: {experiment.geometry.lift_speed: 0.025}}
    - name: lift=0.0125
      knob: lift_speed
      overrides: {experiment.geometry.lift_speed: 0.0125}
      reference: true
  # aor_deg is judged at its target's error; heap size depends on the scene, report only
  tolerance: {heap_height_m: null, heap_radius_m: null}
output: runs/lifting-cylinder-fidelity
