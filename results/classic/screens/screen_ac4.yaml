name: screen_ac4
configs:
  - {config: acrobot_eq, label: narrow_angles, set: {algo.kwargs.learning_rate: lin_0.5, callbacks.growth.width: [0.15, 0.15, 0.15, 0.15, 1.5, 3.0]}}
  - {config: acrobot_eq, label: wide_angles, set: {algo.kwargs.learning_rate: lin_0.5, callbacks.growth.width: [0.35, 0.35, 0.35, 0.35, 1.5, 3.0]}}
  - {config: acrobot_eq, label: narrow_vel, set: {algo.kwargs.learning_rate: lin_0.5, callbacks.growth.width: [0.25, 0.25, 0.25, 0.25, 1.0, 2.0]}}
  - {config: acrobot_eq, label: wide_vel, set: {algo.kwargs.learning_rate: lin_0.5, callbacks.growth.width: [0.25, 0.25, 0.25, 0.25, 2.0, 4.0]}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
