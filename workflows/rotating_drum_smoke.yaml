# Reduced rotating-drum deck for CI and quick checks: a thin drum (7 particle diameters
# long between frictional end walls that turn with it, hence the accepted warning on its
# length), 500 particles, Fr = 9e-3 (the fast end of the rolling regime, so that a short
# spin-up reaches the steady state).
# Rolling friction is low so that the angle answers to sliding friction: with 0.02,
# sliding 0.2 gives 29-31 deg and 0.7 gives 36-38 deg over three seeds.
schema_version: 1
name: rotating-drum-smoke
engine: {executable: liggghts, timeout_s: 300}
material:
  radius: 0.0025              # m
  density: 2500               # kg/m3
  youngs_modulus: 5.0e6       # Pa
  poisson_ratio: 0.3
contact:
  sliding_friction: 0.5
  rolling_friction: 0.02
  rolling_model: epsd2
  restitution: 0.5
  wall_sliding_friction: 0.5
  wall_rolling_friction: 0.02
fidelity: {timestep_fraction: 0.2}
parameters:
  sliding_friction: {low: 0.1, high: 0.9}
experiments:
  - kind: rotating_drum
    geometry:
      particles: 500
      length: 0.035           # m, 7 particle diameters
      froude: 9.0e-3
      spin_up_revolutions: 0.15
      measure_revolutions: 0.2
      frames: 6
    targets: {dynamic_aor_deg: {value: 34.0, error: 2.0}}
output: runs/rotating-drum-smoke
