# Watkins's Q(lambda) (EQ's trace_decay / trace) exists at commits d975379 and 74cb590 only (removed
# at 8e39b70: it did not earn its place, README.md here); run this screen from a checkout of d975379.
name: screen_mc12
configs:
  - {config: mountaincar_eq, label: base}
  - {config: mountaincar_eq, label: tr05, set: {algo.kwargs.trace_decay: 0.5}}
  - {config: mountaincar_eq, label: tr09, set: {algo.kwargs.trace_decay: 0.9}}
  - {config: mountaincar_eq, label: tr09_half_alpha, set: {algo.kwargs.trace_decay: 0.9, algo.kwargs.learning_rate: lin_0.35_0.01_0.3}}
seeds: [70, 71, 72, 73, 74, 75]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
