name: screen_ac6
configs:
  - {config: acrobot_eq, label: lin05_005_05, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5}}
  - {config: acrobot_eq, label: lin05_005_05_T3_03_02, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.kwargs.temperature: lin_3.0_0.3_0.2}}
  - {config: acrobot_eq, label: lin05_005_05_T3_1_03, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.kwargs.temperature: lin_3.0_1.0_0.3}}
  - {config: acrobot_eq, label: lin05_005_05_T10_1_01, set: {algo.kwargs.learning_rate: lin_0.5_0.05_0.5, algo.kwargs.temperature: lin_10.0_1.0_0.1}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
