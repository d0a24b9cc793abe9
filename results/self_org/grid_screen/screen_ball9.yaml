name: screen_ball9
configs:
  - {config: ball_eq, label: a05, set: {algo.kwargs.learning_rate: 0.5}}
  - {config: ball_eq, label: a1, set: {algo.kwargs.learning_rate: 1.0}}
  - {config: ball_eq, label: T002, set: {algo.kwargs.temperature: 0.02}}
  - {config: ball_eq, label: T0005, set: {algo.kwargs.temperature: 0.005}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
