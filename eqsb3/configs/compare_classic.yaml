# The classic-control benchmark (issue 11; python -m eqsb3.sweep --config compare_classic):
# per Gymnasium task, EQ (on MountainCar also, at a constant alpha 0.5, its fixed 8 x 8 Gaussians
# against growth + merging, without and with the value term); tabular Q-learning on a fixed grid (EQ's own config with a
# rectangular basis, no growth, no unification: the same trainer and update rule); SB3's
# DQN, sb3-contrib's QR-DQN (pip install ".[contrib]") and SB3's PPO with RL Baselines3
# Zoo's tuned hyperparameters. 5 seeds each; every cell is an ordinary trainer run: EQ with
# its config's budget, 100k steps on MountainCar (the no-collapse check), 50k on CartPole
# and Acrobot; DQN and QR-DQN the Zoo's 120k on MountainCar and 50k on CartPole, but 50k
# on Acrobot (the Zoo's 100k halved: the threshold comparison is within 50k, and a
# DQN step costs ~100x an EQ step here); PPO its configs' 100k on MountainCar and Acrobot
# (the Zoo's 1M is more than this benchmark affords), the Zoo's 100k on CartPole. Every cell is
# evaluated the same way: greedy mean return over the same 100 episodes (seed 50000) every
# 5k env steps. Output: runs/compare_classic/. The committed run (results/classic/) has
# mountaincar_eq at its settings before 33d386b; MountainCar's EQ, DQN, QR-DQN and PPO at
# today's settings, run again in one sweep: results/classic/mountaincar/. Likewise acrobot_eq
# (normalized output and T 3 there, before its change; acrobot_eq and DQN at today's settings,
# run again together: results/classic/acrobot/).
name: compare_classic
configs:
  - mountaincar_eq
  # These four keep mountaincar_eq's settings from before its T schedule (gamma 1, T 0.1,
  # sigma 1.15 x the cell; alpha lin_0.5 for Q-learning, 0.5 for the others): results/classic/.
  - config: mountaincar_eq              # 8 x 8 cells
    label: mountaincar_qlearning
    set: {<<: &before {algo.kwargs.gamma: 1.0, algo.kwargs.temperature: 0.1,
                       algo.policy_kwargs.width_scale: 1.15},
          algo.kwargs.learning_rate: lin_0.5, algo.policy_kwargs.basis: rectangular,
          callbacks.growth.enabled: false, callbacks.unification.enabled: false}
  - config: mountaincar_eq              # 8 x 8 fixed Gaussians at a constant alpha 0.5 ...
    label: mountaincar_fixed_gaussian
    set: {<<: *before, algo.kwargs.learning_rate: 0.5, callbacks.growth.enabled: false,
          callbacks.unification.enabled: false}
  - config: mountaincar_eq              # ... and with ball_eq's growth and unification
    label: mountaincar_growth_merge     # (scripts/self_org.py's pair, until 57ec12a)
    set: &growth_merge {<<: *before, algo.kwargs.learning_rate: 0.5, callbacks.growth.enabled: true,
          callbacks.growth.coverage: 0.1, callbacks.unification.enabled: true,
          callbacks.unification.a: 50.0, callbacks.unification.b: 0.5,
          callbacks.unification.beta: 0.05, callbacks.unification.threshold: 0.2,
          callbacks.unification.gap_temperature: 0.5, callbacks.unification.count_on: episode}
  - config: mountaincar_eq              # ... and with the value term in eq. 16 (value_weight, b 1):
    label: mountaincar_growth_merge_value  # functions at different heights of V stay apart
    set: {<<: *growth_merge, callbacks.unification.b: 1.0, callbacks.unification.value_weight: 10.0}
  - mountaincar_dqn
  - mountaincar_qrdqn
  - mountaincar_ppo
  - cartpole_eq
  - config: cartpole_eq                 # 3 x 3 x 6 x 6 cells over the region CartPole stays in
    label: cartpole_qlearning
    set: {algo.policy_kwargs.basis: rectangular, callbacks.growth.enabled: false,
          callbacks.unification.enabled: false, algo.policy_kwargs.grid: [3, 3, 6, 6],
          algo.policy_kwargs.grid_bounds: [[-2.4, -3.0, -0.21, -3.5], [2.4, 3.0, 0.21, 3.5]]}
  - cartpole_dqn
  - cartpole_qrdqn
  - cartpole_ppo
  - acrobot_eq
  - config: acrobot_eq                  # 3 x 3 x 3 x 3 x 4 x 4 cells over the whole space
    label: acrobot_qlearning            # (acrobot_eq's T and output before: results/classic/)
    set: {algo.kwargs.temperature: 3.0, algo.policy_kwargs.normalize_output: true,
          algo.policy_kwargs.basis: rectangular, callbacks.growth.enabled: false,
          callbacks.unification.enabled: false, algo.policy_kwargs.centers: null,
          algo.policy_kwargs.grid: [3, 3, 3, 3, 4, 4]}
  - {config: acrobot_dqn, set: {budget.n_timesteps: 50000}}        # the benchmark's budget
  - {config: acrobot_qrdqn, set: {budget.n_timesteps: 50000}}
  - acrobot_ppo
seeds: [0, 1, 2, 3, 4]          # every cell runs once per seed
set: {}                         # every config carries its own budget, evaluation and checkpoints
plot: true                      # learning curves and the final-metrics table at the end
report:                         # first step at which the greedy mean return reaches these
  thresholds: {MountainCar-v0: -110, CartPole-v1: 475, Acrobot-v1: -100}
