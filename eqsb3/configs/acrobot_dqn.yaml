# DQN on Acrobot-v1: the baseline of the classic-control benchmark, with the
# tuned hyperparameters of RL Baselines3 Zoo hyperparams/dqn.yml, entry Acrobot-v1
# (DLR-RM/rl-baselines3-zoo at commit 22e3ff2).
# Goal: greedy mean return >= -100 (the Zoo's DQN: -76.6 after 100k)
# Evaluated greedily on 100 episodes every 5k steps.
env:
  id: Acrobot-v1
  n_envs: 1
algo:
  name: dqn                  # stable_baselines3.DQN
  policy: MlpPolicy
  kwargs:
    learning_rate: 0.00063
    batch_size: 128
    buffer_size: 50000
    learning_starts: 0
    gamma: 0.99
    target_update_interval: 250
    train_freq: 4
    gradient_steps: -1
    exploration_fraction: 0.12
    exploration_final_eps: 0.1
  policy_kwargs:
    net_arch: [256, 256]
budget:
  n_timesteps: 100000          # the Zoo's n_timesteps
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
