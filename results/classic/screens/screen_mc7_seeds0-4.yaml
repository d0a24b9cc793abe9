name: screen_mc7_seeds0-4
configs:
  - {config: mountaincar_eq, label: g099_w08_lin07_002_03, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3}}
seeds: [0, 1, 2, 3, 4]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
