name: screen_ball11
configs:
  - {config: ball_eq, label: g3x1, set: {algo.policy_kwargs.grid: [3, 1]}}
  - {config: ball_eq, label: g5x1, set: {algo.policy_kwargs.grid: [5, 1]}}
  - {config: ball_eq, label: g7x1, set: {algo.policy_kwargs.grid: [7, 1]}}
  - {config: ball_eq, label: g3x2, set: {algo.policy_kwargs.grid: [3, 2]}}
  - {config: ball_eq, label: g7x2, set: {algo.policy_kwargs.grid: [7, 2]}}
  - {config: ball_eq, label: g5x3, set: {algo.policy_kwargs.grid: [5, 3]}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
