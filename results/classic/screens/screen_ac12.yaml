name: screen_ac12
configs:
  - {config: acrobot_eq, label: gamma1, set: {algo.kwargs.gamma: 1.0}}
  - {config: acrobot_eq, label: alpha03, set: {algo.kwargs.learning_rate: 0.3}}
  - {config: acrobot_eq, label: coverage035, set: {callbacks.growth.coverage: 0.35}}
seeds: [13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
