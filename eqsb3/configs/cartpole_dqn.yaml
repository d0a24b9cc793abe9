# DQN on CartPole-v1: the baseline of the classic-control benchmark, with the
# tuned hyperparameters of RL Baselines3 Zoo hyperparams/dqn.yml, entry CartPole-v1
# (DLR-RM/rl-baselines3-zoo at commit 22e3ff2).
# Goal: greedy mean return >= 475 (the Zoo's DQN: 500 after 50k)
# Evaluated greedily on 100 episodes every 5k steps.
env:
  id: CartPole-v1
  n_envs: 1
algo:
  name: dqn                  # stable_baselines3.DQN
  policy: MlpPolicy
  kwargs:
    learning_rate: 0.0023
    batch_size: 64
    buffer_size: 100000
    learning_starts: 1000
    gamma: 0.99
    target_update_interval: 10
    train_freq: 256
    gradient_steps: 128
    exploration_fraction: 0.16
    exploration_final_eps: 0.04
  policy_kwargs:
    net_arch: [256, 256]
budget:
  n_timesteps: 50000          # the Zoo's n_timesteps
  n_episodes: null
seeds: [0]
callbacks:
  checkpoint:
    save_freq: 50000
  evaluation:
    at_trials: null
    every_steps: 5000           # greedy mean return over 100 episodes every 5k env steps
    n_episodes: 100
    seed: 50000                 # the same 100 start states at every point, for every algorithm
    rules: [greedy]
    n_envs: 10
logging:
  tensorboard: true
  progress_bar: auto
  log_interval: 10
