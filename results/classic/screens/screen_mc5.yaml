name: screen_mc5
configs:
  - {config: mountaincar_eq, label: g099_w08, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8}}
  - {config: mountaincar_eq, label: g099_w08_lin02, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.2}}
  - {config: mountaincar_eq, label: g099_T003, set: {algo.kwargs.gamma: 0.99, algo.kwargs.temperature: 0.03}}
  - {config: mountaincar_eq, label: g099_lin1, set: {algo.kwargs.gamma: 0.99, algo.kwargs.learning_rate: lin_1.0}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
