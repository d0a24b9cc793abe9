name: screen_ac13
configs:
  - {config: acrobot_eq, label: vel_narrow, set: {callbacks.growth.width: [0.25, 0.25, 0.25, 0.25, 1.0, 2.0]}}
  - {config: acrobot_eq, label: vel_wide, set: {callbacks.growth.width: [0.25, 0.25, 0.25, 0.25, 2.0, 4.0]}}
  - {config: acrobot_eq, label: angle_narrow, set: {callbacks.growth.width: [0.2, 0.2, 0.2, 0.2, 1.5, 3.0]}}
seeds: [13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
