name: screen_mc9
configs:
  - {config: mountaincar_eq, label: mc7, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3}}
  - {config: mountaincar_eq, label: mc7_T1_01_01, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.kwargs.temperature: lin_1.0_0.1_0.1}}
  - {config: mountaincar_eq, label: mc7_T1_01_005, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.kwargs.temperature: lin_1.0_0.1_0.05}}
  - {config: mountaincar_eq, label: mc7_T2_01_01, set: {algo.kwargs.gamma: 0.99, algo.policy_kwargs.width_scale: 0.8, algo.kwargs.learning_rate: lin_0.7_0.02_0.3, algo.kwargs.temperature: lin_2.0_0.1_0.1}}
  - {config: mountaincar_eq, label: base_T1_01_01, set: {algo.kwargs.temperature: lin_1.0_0.1_0.1}}
seeds: [40, 41, 42, 43, 44, 45]
set:
  logging.tensorboard: false
  logging.progress_bar: false
  callbacks.checkpoint.enabled: false
plot: true
report:
  thresholds: {MountainCar-v0: -110}
