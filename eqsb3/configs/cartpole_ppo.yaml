# PPO on CartPole-v1: the baseline of the classic-control benchmark, with the
# tuned hyperparameters of RL Baselines3 Zoo hyperparams/ppo.yml, entry CartPole-v1
# (DLR-RM/rl-baselines3-zoo at commit 22e3ff2); `lin_<x>` is the Zoo's linear schedule
# from x at the start to 0 at the end of the budget.
# Goal: greedy mean return >= 475.
# Evaluated greedily on 100 episodes every 5k steps.
env:
  id: CartPole-v1
  n_envs: 8
algo:
  name: ppo                  # stable_baselines3.PPO
  policy: MlpPolicy
  kwargs:
    n_steps: 32
    batch_size: 256
    gae_lambda: 0.8
    gamma: 0.98
    n_epochs: 20
    ent_coef: 0.0
    learning_rate: lin_0.001
    clip_range: lin_0.2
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
