name: screen_ball3
configs:
  - ball_eq
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [400]
  callbacks.evaluation.n_episodes: 200
grid:
  algo.policy_kwargs.grid: [[4, 4], [4, 2], [3, 3], [4, 3]]
plot: true
