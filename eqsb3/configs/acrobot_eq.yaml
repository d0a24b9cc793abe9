# EQ on Acrobot-v1 (Gymnasium), the classic-control benchmark: no hand-written centres.
# A grid over Acrobot's six observations (cos and sin of both joint angles, both angular
# velocities) would need 4^6 = 4096 functions at the default 4 per axis; instead the basis
# starts empty (`centers: []`) and growth places a Gaussian where the visited state is more
# than 1.55 standard deviations from every centre (coverage 0.3; the first one's std per
# axis from growth.width; each later one takes its nearest neighbour's; about 640 at 50k).
# Normalized output, initial values 0 (optimistic: every return is negative), T = 3
# (measured, 3 seeds, greedy at 50k: T = 0.1 -204 / -217 / -190, T = 1 -158 / -145 / -140,
# T = 3 -121 / -131 / -119, T = 5 and 10 no better). No unification. Issue 11's target,
# greedy mean return >= -100 within 50k steps, is NOT met: best -100.4 (seed 0, 35k).
# Evaluated greedily on 100 episodes every 5k steps, as the DQN / QR-DQN / PPO configs.
env:
  id: Acrobot-v1
  n_envs: 1
algo:
  name: eq
  policy: RBFPolicy
  kwargs:
    learning_rate: 0.25         # alpha (eq. 10)
    gamma: 0.99                 # discount (eq. 9), the Zoo's DQN's
    temperature: 3.0            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian
    centers: []                 # start empty: growth places every function
    normalize_output: true      # U = sum W B / sum B
    initial_value: 0.0          # optimistic: the reward is -1 a step until the goal
budget:
  n_timesteps: 50000
  n_episodes: null
seeds: [0]
callbacks:
  growth:
    enabled: true
    coverage: 0.3
    width: [0.25, 0.25, 0.25, 0.25, 1.5, 3.0]  # cos, sin (joint 1), cos, sin (joint 2), both velocities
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
