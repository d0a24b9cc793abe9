name: screen_acv
configs:
  - {config: acrobot_eq, label: base}
  - config: acrobot_eq
    label: merge_v10
    set: &gm {callbacks.unification.enabled: true, callbacks.unification.a: 50.0,
          callbacks.unification.b: 1.0, callbacks.unification.beta: 0.05,
          callbacks.unification.threshold: 0.2, callbacks.unification.gap_temperature: 0.5,
          callbacks.unification.count_on: episode, callbacks.unification.value_weight: 10.0}
  - {config: acrobot_eq, label: merge_v10_cov05, set: {<<: *gm, callbacks.growth.coverage: 0.5}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {Acrobot-v1: -100}
