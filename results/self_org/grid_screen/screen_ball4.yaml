name: screen_ball4
configs:
  - {config: ball_eq, label: g41, set: {algo.policy_kwargs.grid: [4, 1]}}
  - {config: ball_eq, label: g52, set: {algo.policy_kwargs.grid: [5, 2]}}
  - {config: ball_eq, label: g62, set: {algo.policy_kwargs.grid: [6, 2]}}
  - {config: ball_eq, label: g42_th025, set: {algo.policy_kwargs.grid: [4, 2], callbacks.unification.threshold: 0.25}}
  - {config: ball_eq, label: g42_a05, set: {algo.policy_kwargs.grid: [4, 2], algo.kwargs.learning_rate: 0.5}}
  - {config: ball_eq, label: g82, set: {algo.policy_kwargs.grid: [8, 2]}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [400]
  callbacks.evaluation.n_episodes: 200
plot: true
