# Acrobot-v1 again (issue 11), after acrobot_eq's new settings: the shipped acrobot_eq (the
# paper's unnormalized output, T 8), the same config with its settings before
# (acrobot_eq_before: normalized output, T 3, the runs of results/classic/, which it should
# reproduce), and SB3's DQN with RL Zoo's hyperparameters at the benchmark's 50k steps, in
# one sweep on compare_classic's seeds. Run by
#   python -m eqsb3.sweep --config results/classic/acrobot/compare_acrobot.yaml --log-dir runs
name: compare_acrobot
configs:
  - acrobot_eq
  - config: acrobot_eq
    label: acrobot_eq_before
    set: {algo.kwargs.temperature: 3.0, algo.policy_kwargs.normalize_output: true}
  - {config: acrobot_dqn, set: {budget.n_timesteps: 50000}}        # compare_classic's budget
seeds: [0, 1, 2, 3, 4]
set: {}
plot: true
report:
  thresholds: {Acrobot-v1: -100}
