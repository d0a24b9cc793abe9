# EQ on Acrobot-v1 (Gymnasium), the classic-control benchmark: no hand-written centres.
# A grid over Acrobot's six observations (cos and sin of both joint angles, both angular
# velocities) would need 4^6 = 4096 functions at the default 4 per axis; instead the basis
# starts empty (`centers: []`) and growth places a Gaussian where the visited state is more
# than 1.55 standard deviations from every centre (coverage 0.3; the first one's std per
# axis from growth.width; each later one takes its nearest neighbour's; about 680 at 50k).
# The paper's output U = sum W B (eq. 3, not normalized): far from every centre U falls back
# to the initial value 0, above every return (the reward is -1 a step), so the greedy and
# Boltzmann rules are drawn to where the basis is thin. T = 8 (eq. 27), alpha 0.25.
# Measured (results/classic/screens/, greedy mean over 100 episodes, -100 within 50k steps):
# the normalized output used before (T 3) on none of seeds 10-12 (screen_acv's base, ending
# at -154.2) or 0-4 (results/classic/, -132.3); this config on 6 of 6 screen seeds 13-18
# (screen_ac10: at 44.2k on average, ending at -100.1), T 3 / 6 / 12 on 1 / 4 / 1 of 6,
# alpha 0.2 with T 6 on 2 of 6 (screen_ac9, screen_ac10). Picked there, among 7 unnormalized
# variants. On the benchmark's seeds 0-4 (held out, results/classic/acrobot/) only 2 of 5
# reach -100 within 50k (ending at -105.3 on average, against -132.3 before): issue 11's
# target (4 of 5) is NOT met.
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
    temperature: 8.0            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian
    centers: []                 # start empty: growth places every function
    normalize_output: false     # U = sum W B (eq. 3, the paper's)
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
