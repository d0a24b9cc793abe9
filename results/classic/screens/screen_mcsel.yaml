name: screen_mcsel
configs:
  - config: mountaincar_eq
    label: gmv
    set: {algo.kwargs.learning_rate: 0.5, callbacks.growth.enabled: true,
          callbacks.growth.coverage: 0.1, callbacks.unification.enabled: true,
          callbacks.unification.a: 50.0, callbacks.unification.beta: 0.05,
          callbacks.unification.threshold: 0.2, callbacks.unification.gap_temperature: 0.5,
          callbacks.unification.count_on: episode}
    grid:
      callbacks.unification.value_weight: [3.0, 10.0, 30.0]
      callbacks.unification.b: [0.5, 1.0]
seeds: [0, 1, 2]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
