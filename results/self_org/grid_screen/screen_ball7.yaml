name: screen_ball7
configs:
  - {config: ball_eq, label: base}
  - {config: ball_eq, label: th025, set: {callbacks.unification.threshold: 0.25}}
  - {config: ball_eq, label: th03, set: {callbacks.unification.threshold: 0.3}}
  - {config: ball_eq, label: th04, set: {callbacks.unification.threshold: 0.4}}
  - {config: ball_eq, label: th03_a05, set: {callbacks.unification.threshold: 0.3, algo.kwargs.learning_rate: 0.5}}
  - {config: ball_eq, label: beta002, set: {callbacks.unification.beta: 0.02}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
