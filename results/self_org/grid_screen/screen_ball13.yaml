name: screen_ball13
configs:
  - {config: ball_eq, label: g09, set: {algo.kwargs.gamma: 0.9}}
  - {config: ball_eq, label: g095, set: {algo.kwargs.gamma: 0.95}}
  - {config: ball_eq, label: g097, set: {algo.kwargs.gamma: 0.97}}
  - {config: ball_eq, label: g0995, set: {algo.kwargs.gamma: 0.995}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
