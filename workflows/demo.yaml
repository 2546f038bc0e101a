# The README's main job: a small real calibration. Which rolling friction makes 2.5 mm
# spheres (sliding friction 0.5) stand at the 26 +- 1.5 deg angle of repose measured in a
# lifting-cylinder test? Five smoke-size runs (560 particles) of a full factorial, their
# response curve, the band of the target, and a verdict. About half a minute on 2 cores.
# 560 particles make the cylinder 10.1 particles across, above the 10 below which demcal
# warns (500 gave 9.7 and the warning; a lower fill of 500, fill_aspect 0.5, cleared it
# but flattened the response to an `ambiguous` verdict, measured).
schema_version: 1
name: demo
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
parameters:
  rolling_friction: {low: 0.05, high: 0.45}
experiments:
  - kind: lifting_cylinder
    geometry: {particles: 560, fill_aspect: 0.6, lift_speed: 0.025}
    targets: {aor_deg: {value: 26.0, error: 1.5}}
calibration: {method: factorial, levels: 5}
output: runs/demo
