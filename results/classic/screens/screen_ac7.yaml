name: screen_ac7
configs:
  - {config: acrobot_eq, label: lin05_005_05, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5}}
  - {config: acrobot_eq, label: lin05_005_05_unnormalized, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.policy_kwargs.normalize_output: false}}
  - {config: acrobot_eq, label: lin05_005_05_cov05_err1, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, callbacks.growth.coverage: 0.5, callbacks.growth.error_factor: 1.0}}
  - {config: acrobot_eq, label: lin05_005_05_cov04, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, callbacks.growth.coverage: 0.4}}
  - {config: acrobot_eq, label: lin05_005_05_g098, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.kwargs.gamma: 0.98}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
