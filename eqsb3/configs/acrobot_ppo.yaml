# PPO on Acrobot-v1: the baseline of the classic-control benchmark, with the
# tuned hyperparameters of RL Baselines3 Zoo hyperparams/ppo.yml, entry Acrobot-v1
# (DLR-RM/rl-baselines3-zoo at commit 22e3ff2), its `normalize: true` as env.normalize
# (VecNormalize of observations and rewards, gamma from algo.kwargs; saved as vecnormalize.pkl).
# Budget: the Zoo trains 1e6 steps; this benchmark affords 100k (see budget below).
# Goal: greedy mean return >= -100.
# Evaluated greedily on 100 episodes every 5k steps.
env:
  id: Acrobot-v1
  n_envs: 16
  normalize: true
algo:
  name: ppo                  # stable_baselines3.PPO
  policy: MlpPolicy
  kwargs:
    n_steps: 256
    gae_lambda: 0.94
    gamma: 0.99
    n_epochs: 4
    ent_coef: 0.0
budget:
  n_timesteps: 100000          # the Zoo's n_timesteps is 1000000; 100k is what this benchmark affords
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
