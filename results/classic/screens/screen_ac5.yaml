name: screen_ac5
configs:
  - {config: acrobot_eq, label: base}
  - {config: acrobot_eq, label: lin05_002_03, set: {algo.kwargs.learning_rate: lin_0.5_0.02_0.3}}
  - {config: acrobot_eq, label: lin07_002_03, set: {algo.kwargs.learning_rate: lin_0.7_0.02_0.3}}
  - {config: acrobot_eq, label: lin05_005_05, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5}}
  - {config: acrobot_eq, label: lin1_005_03, set: {algo.kwargs.learning_rate: lin_1.0_0.05_0.3}}
  - {config: acrobot_eq, label: lin05_002_03_T1, set: {algo.kwargs.learning_rate: lin_0.5_0.02_0.3, algo.kwargs.temperature: 1.0}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
