name: screen_mcv
configs:
  - {config: mountaincar_eq, label: fixed8_lin}
  - config: mountaincar_eq
    label: v_g8_lin
    set: &gm {callbacks.growth.enabled: true, callbacks.growth.coverage: 0.1,
          callbacks.unification.enabled: true, callbacks.unification.a: 50.0,
          callbacks.unification.b: 1.0, callbacks.unification.beta: 0.05,
          callbacks.unification.threshold: 0.2, callbacks.unification.gap_temperature: 0.5,
          callbacks.unification.count_on: episode, callbacks.unification.value_weight: 10.0}
  - {config: mountaincar_eq, label: v_g12_c05, set: {<<: *gm, algo.policy_kwargs.grid: [12, 12], algo.kwargs.learning_rate: 0.5}}
  - {config: mountaincar_eq, label: v_g12_lin, set: {<<: *gm, algo.policy_kwargs.grid: [12, 12]}}
  - {config: mountaincar_eq, label: v_g16_lin, set: {<<: *gm, algo.policy_kwargs.grid: [16, 16]}}
seeds: [10, 11, 12]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
