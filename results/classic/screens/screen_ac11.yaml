# Watkins's Q(lambda) (EQ's trace_decay / trace) exists at commits d975379 and 74cb590 only (removed
# at 8e39b70: it did not earn its place, README.md here); run this screen from a checkout of d975379.
name: screen_ac11
configs:
  - {config: acrobot_eq, label: tr09_a01_T8, set: {algo.kwargs.trace_decay: 0.9, algo.kwargs.learning_rate: 0.1}}
  - {config: acrobot_eq, label: tr09_a01_T3, set: {algo.kwargs.trace_decay: 0.9, algo.kwargs.learning_rate: 0.1, algo.kwargs.temperature: 3.0}}
  - {config: acrobot_eq, label: tr07_a01_T3, set: {algo.kwargs.trace_decay: 0.7, algo.kwargs.learning_rate: 0.1, algo.kwargs.temperature: 3.0}}
  - {config: acrobot_eq, label: tr09_a005_T3, set: {algo.kwargs.trace_decay: 0.9, algo.kwargs.learning_rate: 0.05, algo.kwargs.temperature: 3.0}}
  - {config: acrobot_eq, label: tr09_lin02_T3, set: {algo.kwargs.trace_decay: 0.9, algo.kwargs.learning_rate: lin_0.2_0.02_1.0, algo.kwargs.temperature: 3.0}}
seeds: [13, 14, 15, 16, 17, 18]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
