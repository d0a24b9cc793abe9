name: screen_ac2
configs:
  - {config: acrobot_eq, label: lin05, set: {algo.kwargs.learning_rate: lin_0.5}}
  - {config: acrobot_eq, label: a05, set: {algo.kwargs.learning_rate: 0.5}}
  - {config: acrobot_eq, label: g1, set: {algo.kwargs.gamma: 1.0}}
  - {config: acrobot_eq, label: g1_lin05, set: {algo.kwargs.gamma: 1.0, algo.kwargs.learning_rate: lin_0.5}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
