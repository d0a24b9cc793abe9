name: screen_mc8
configs:
  - {config: mountaincar_eq, label: c_init5, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.policy_kwargs.initial_value: 5.0}}
  - {config: mountaincar_eq, label: c_init20, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.policy_kwargs.initial_value: 20.0}}
seeds: [22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
