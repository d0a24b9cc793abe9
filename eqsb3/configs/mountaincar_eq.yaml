# EQ on MountainCar-v0 (Gymnasium), the classic-control benchmark: 8 x 8 Gaussians over the
# whole (position, velocity) space (sigma 0.8 x the grid cell), normalized output, initial
# values 0 (optimistic: the reward is -1 a step until the goal), gamma 0.99, alpha from 0.7
# down to 0.02 over the first 30% of the 100k-step budget, then 0.02 (fast while the car
# learns to swing, then almost held), and, beyond the paper, T of eq. 27 from 2 down to 0.1
# over the first 5% (explore, then act almost greedily). No growth, no unification: on this
# task both were measured to make it worse. Issue 11's targets, per seed: greedy mean return
# >= -110 within 20k steps and still >= -115 at 100k. The T schedule was picked among three
# on screen seeds 46-57 (both targets on 9 of 12 seeds; without it 7 of 12), then met them on
# 7 of 12 new seeds (58-69; without it 5 of 12): results/classic/screens/screen_mc9-11. The
# config before (gamma 1, sigma 1.15 x the cell, alpha lin_0.5, T 0.1) met them on none of
# the benchmark's 5 seeds (it ends near -125). On the benchmark's seeds 0-4 this config meets
# both on 4 of 5 (seed 0 reaches -110 at 30k), beside DQN in one run: results/classic/mountaincar/.
# Evaluated greedily on 100 episodes every 5k steps, as the DQN / QR-DQN / PPO configs.
env:
  id: MountainCar-v0
  n_envs: 1
algo:
  name: eq
  policy: RBFPolicy
  kwargs:
    learning_rate: lin_0.7_0.02_0.3   # alpha (eq. 10): 0.7 to 0.02 over the first 30%, then 0.02
    gamma: 0.99                 # discount (eq. 9)
    temperature: lin_2.0_0.1_0.05     # T of the Boltzmann rule (eq. 27): 2 to 0.1 over the first 5%
  policy_kwargs:
    basis: gaussian
    grid: [8, 8]                # 64 functions, the issue's cap
    width_scale: 0.8            # Gaussian sigma: 0.8 x the grid cell (default 1.15)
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
