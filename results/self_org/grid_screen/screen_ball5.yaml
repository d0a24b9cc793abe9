name: screen_ball5
configs:
- config: ball_eq
  label: g55
  set:
    algo.policy_kwargs.grid:
    - 5
    - 5
- config: ball_eq
  label: g66
  set:
    algo.policy_kwargs.grid:
    - 6
    - 6
seeds:
- 100
- 101
- 102
- 103
- 104
- 105
- 106
- 107
- 108
- 109
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials:
  - 400
  callbacks.evaluation.n_episodes: 200
plot: true
