name: screen_mcw
configs:
  - {config: mountaincar_eq, label: w06, set: {algo.policy_kwargs.width_scale: 0.6}}
  - {config: mountaincar_eq, label: w08, set: {algo.policy_kwargs.width_scale: 0.8}}
  - {config: mountaincar_eq, label: w15, set: {algo.policy_kwargs.width_scale: 1.5}}
  - {config: mountaincar_eq, label: w08_l02, set: {algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.2}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
