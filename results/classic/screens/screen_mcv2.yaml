name: screen_mcv2
configs:
  - config: mountaincar_eq
    label: err3_cap64
    set: &gm {callbacks.growth.enabled: true, callbacks.growth.coverage: 1.0, callbacks.growth.error_factor: 3.0,
          callbacks.growth.max_basis: 64,
          callbacks.unification.enabled: true, callbacks.unification.a: 50.0,
          callbacks.unification.b: 1.0, callbacks.unification.beta: 0.05,
          callbacks.unification.threshold: 0.2, callbacks.unification.gap_temperature: 0.5,
          callbacks.unification.count_on: episode, callbacks.unification.value_weight: 10.0}
  - {config: mountaincar_eq, label: err2_cap64, set: {<<: *gm, callbacks.growth.error_factor: 2.0}}
  - {config: mountaincar_eq, label: err3_cap100, set: {<<: *gm, callbacks.growth.max_basis: 100}}
  - {config: mountaincar_eq, label: err3_nomerge_cap100, set: {<<: *gm, callbacks.growth.max_basis: 100, callbacks.unification.enabled: false}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
