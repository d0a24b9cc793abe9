name: screen_act2
configs:
  - {config: acrobot_eq, label: T8}
  - {config: acrobot_eq, label: T_lin12_3_06, set: {algo.kwargs.temperature: lin_12.0_3.0_0.6}}
seeds: [19, 20, 21, 22, 23, 24]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
