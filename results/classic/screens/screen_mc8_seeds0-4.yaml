name: screen_mc8_seeds0-4
configs:
  - {config: mountaincar_eq, label: c_init5, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.policy_kwargs.initial_value: 5.0}}
seeds: [0, 1, 2, 3, 4]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
