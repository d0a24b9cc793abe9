name: screen_ac8
configs:
  - {config: acrobot_eq, label: un_const025, set: {algo.policy_kwargs.normalize_output: false}}
  - {config: acrobot_eq, label: un_lin07_005_05, set: {algo.kwargs.learning_rate: lin_0.7_0.05_0.5, algo.policy_kwargs.normalize_output: false}}
  - {config: acrobot_eq, label: un_lin1_005_05, set: {algo.kwargs.learning_rate: lin_1.0_0.05_0.5, algo.policy_kwargs.normalize_output: false}}
  - {config: acrobot_eq, label: un_lin05_005_05_cov04, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.policy_kwargs.normalize_output: false, callbacks.growth.coverage: 0.4}}
  - {config: acrobot_eq, label: un_lin05_005_05_T1, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 1.0}}
  - {config: acrobot_eq, label: un_lin05_005_05_T6, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 6.0}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
