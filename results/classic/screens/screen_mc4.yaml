name: screen_mc4
configs:
  - {config: mountaincar_eq, label: base}
  - {config: mountaincar_eq, label: g099, set: {algo.kwargs.gamma: 0.99}}
  - {config: mountaincar_eq, label: g098, set: {algo.kwargs.gamma: 0.98}}
  - {config: mountaincar_eq, label: g0995, set: {algo.kwargs.gamma: 0.995}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
