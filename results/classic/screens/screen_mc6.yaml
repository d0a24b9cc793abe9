name: screen_mc6
configs:
  - {config: mountaincar_eq, label: g6x10, set: {algo.policy_kwargs.grid: [6, 10]}}
  - {config: mountaincar_eq, label: g4x16, set: {algo.policy_kwargs.grid: [4, 16]}}
  - {config: mountaincar_eq, label: g10x6, set: {algo.policy_kwargs.grid: [10, 6]}}
  - {config: mountaincar_eq, label: g5x12, set: {algo.policy_kwargs.grid: [5, 12]}}
  - {config: mountaincar_eq, label: g6x10_g099_w08_lin02, set: {algo.policy_kwargs.grid: [6, 10], algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.2}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
