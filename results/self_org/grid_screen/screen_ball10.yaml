name: screen_ball10
configs:
  - {config: ball_eq, label: gt025, set: {callbacks.unification.gap_temperature: 0.25}}
  - {config: ball_eq, label: gt1, set: {callbacks.unification.gap_temperature: 1.0}}
  - {config: ball_eq, label: a25, set: {callbacks.unification.a: 25.0}}
  - {config: ball_eq, label: a100, set: {callbacks.unification.a: 100.0}}
  - {config: ball_eq, label: b025, set: {callbacks.unification.b: 0.25}}
  - {config: ball_eq, label: b1, set: {callbacks.unification.b: 1.0}}
  - {config: ball_eq, label: cov005, set: {callbacks.growth.coverage: 0.05}}
  - {config: ball_eq, label: cov02, set: {callbacks.growth.coverage: 0.2}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
