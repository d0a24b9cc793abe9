name: screen_act
configs:
  - {config: acrobot_eq, label: T_lin8_2_05, set: {algo.kwargs.temperature: lin_8.0_2.0_0.5}}
  - {config: acrobot_eq, label: T_lin8_1_08, set: {algo.kwargs.temperature: lin_8.0_1.0_0.8}}
  - {config: acrobot_eq, label: T_lin12_3_06, set: {algo.kwargs.temperature: lin_12.0_3.0_0.6}}
seeds: [13, 14, 15, 16, 17, 18]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
