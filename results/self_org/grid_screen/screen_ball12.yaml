name: screen_ball12
configs:
  - {config: ball_eq, label: iv0, set: {algo.policy_kwargs.initial_value: 0.0}}
  - {config: ball_eq, label: iv025, set: {algo.policy_kwargs.initial_value: 0.25}}
  - {config: ball_eq, label: iv05, set: {algo.policy_kwargs.initial_value: 0.5}}
  - {config: ball_eq, label: iv075, set: {algo.policy_kwargs.initial_value: 0.75}}
  - {config: ball_eq, label: iv15, set: {algo.policy_kwargs.initial_value: 1.5}}
seeds: [100, 101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
  callbacks.evaluation.at_trials: [100, 200, 400]
  callbacks.evaluation.n_episodes: 200
plot: true
