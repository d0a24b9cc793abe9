name: screen_ball14
configs:
  - {config: ball_eq, label: w03, set: {algo.policy_kwargs.width_scale: 0.3}}
  - {config: ball_eq, label: w04, set: {algo.policy_kwargs.width_scale: 0.4}}
  - {config: ball_eq, label: w06, set: {algo.policy_kwargs.width_scale: 0.6}}
  - {config: ball_eq, label: w04g097, set: {algo.policy_kwargs.width_scale: 0.4, algo.kwargs.gamma: 0.97}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
