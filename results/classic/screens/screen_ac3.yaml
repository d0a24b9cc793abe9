name: screen_ac3
configs:
  - {config: acrobot_eq, label: lin1, set: {algo.kwargs.learning_rate: lin_1.0}}
  - {config: acrobot_eq, label: lin15, set: {algo.kwargs.learning_rate: lin_1.5}}
  - {config: acrobot_eq, label: lin1_T5, set: {algo.kwargs.learning_rate: lin_1.0, algo.kwargs.temperature: 5.0}}
  - {config: acrobot_eq, label: lin1_cov02, set: {algo.kwargs.learning_rate: lin_1.0, callbacks.growth.coverage: 0.2}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
