# MountainCar-v0 again (issue 11), after mountaincar_eq's new settings: the shipped
# mountaincar_eq (T schedule, gamma 0.99, alpha lin_0.7_0.02_0.3, sigma 0.8 x the cell), the
# same config with its settings before (mountaincar_eq_before: the runs of results/classic/,
# which it should reproduce), SB3's DQN, sb3-contrib's QR-DQN and SB3's PPO with RL Zoo's
# hyperparameters, in one sweep on compare_classic's seeds. Run by
#   python -m eqsb3.sweep --config results/classic/mountaincar/compare_mountaincar.yaml --log-dir runs
name: compare_mountaincar
configs:
  - mountaincar_eq
  - config: mountaincar_eq
    label: mountaincar_eq_before
    set: {algo.kwargs.learning_rate: lin_0.5, algo.kwargs.gamma: 1.0, algo.kwargs.temperature: 0.1,
          algo.policy_kwargs.width_scale: 1.15}
  - mountaincar_dqn
  - mountaincar_qrdqn                   # added afterwards (the sweep resumed): all four learners in one run
  - mountaincar_ppo
seeds: [0, 1, 2, 3, 4]
set: {}
plot: true
report:
  thresholds: {MountainCar-v0: -110}
