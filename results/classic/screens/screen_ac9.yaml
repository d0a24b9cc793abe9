name: screen_ac9
configs:
  - {config: acrobot_eq, label: un_const025, set: {algo.policy_kwargs.normalize_output: false}}
  - {config: acrobot_eq, label: un_const025_T6, set: {algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 6.0}}
  - {config: acrobot_eq, label: un_const05_T6, set: {algo.kwargs.learning_rate: 0.5, algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 6.0}}
  - {config: acrobot_eq, label: un_lin05_005_05_T6, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 6.0}}
seeds: [13, 14, 15, 16, 17, 18]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
