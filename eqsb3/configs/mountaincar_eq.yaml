# EQ on MountainCar-v0 (Gymnasium), the classic-control benchmark: 8 x 8 Gaussians over the
# whole (position, velocity) space, normalized output, initial values 0 (optimistic: the
# reward is -1 a step until the goal), T = 0.1, gamma = 1 (undiscounted) and alpha from 0.5
# linearly down to 0 at the end of the budget (RL Zoo's lin_<x>), which stops the late
# drift of the greedy policy that a constant alpha shows (-142 / -155 / -142 at 100k).
# No growth, no unification: on this task both were measured to make it worse.
# Issue 11's targets (greedy mean return >= -110 within 20k steps and still >= -115 at
# 100k, <= 64 functions) are NOT met with the options that exist: 3 seeds, first >= -110
# at 15k / never / 15k, then -125 / -126 / -126 at 100k. gamma 0.99, width_scale 0.8 and
# learning_rate lin_0.7_0.02_0.3 meet both on 10 of the 18 screen seeds it was picked on, but on
# 2 of the benchmark's 5, and with initial_value 5 as well 3 of 5 (results/classic/screens/
# screen_mc7, screen_mc8): not adopted.
# Evaluated greedily on 100 episodes every 5k steps, as the DQN / QR-DQN / PPO configs.
env:
  id: MountainCar-v0
  n_envs: 1
algo:
  name: eq
  policy: RBFPolicy
  kwargs:
    learning_rate: lin_0.5      # alpha (eq. 10): 0.5 x the fraction of the budget left
    gamma: 1.0                  # discount (eq. 9)
    temperature: 0.1            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian
    grid: [8, 8]                # 64 functions, the issue's cap
    normalize_output: true      # U = sum W B / sum B
    initial_value: 0.0
budget:
  n_timesteps: 100000           # the no-collapse check of issue 11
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
