name: screen_mc3
configs:
  - {config: mountaincar_eq, label: lin1, set: {algo.kwargs.learning_rate: lin_1.0}}
  - {config: mountaincar_eq, label: lin15, set: {algo.kwargs.learning_rate: lin_1.5}}
  - {config: mountaincar_eq, label: lin1_T005, set: {algo.kwargs.learning_rate: lin_1.0, algo.kwargs.temperature: 0.05}}
  - {config: mountaincar_eq, label: lin1_T02, set: {algo.kwargs.learning_rate: lin_1.0, algo.kwargs.temperature: 0.2}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
