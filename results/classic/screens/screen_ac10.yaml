name: screen_ac10
configs:
  - {config: acrobot_eq, label: un_const025_T8, set: {algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 8.0}}
  - {config: acrobot_eq, label: un_const025_T12, set: {algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 12.0}}
  - {config: acrobot_eq, label: un_const02_T6, set: {algo.kwargs.learning_rate: 0.2, algo.policy_kwargs.normalize_output: false, algo.kwargs.temperature: 6.0}}
seeds: [13, 14, 15, 16, 17, 18]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
