name: screen_ball8
configs:
  - {config: ball_eq, label: v1, set: {callbacks.unification.value_weight: 1.0}}
  - {config: ball_eq, label: v3, set: {callbacks.unification.value_weight: 3.0}}
  - {config: ball_eq, label: v10, set: {callbacks.unification.value_weight: 10.0}}
  - {config: ball_eq, label: v3_b1, set: {callbacks.unification.value_weight: 3.0, callbacks.unification.b: 1.0}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
