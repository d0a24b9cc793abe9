# EQ on CartPole-v1 (Gymnasium), the classic-control benchmark: no hand-written centres.
# CartPole's velocities are unbounded, so the Gaussian basis starts empty and growth places
# every function where the cart goes (a new one where the largest activation is below
# `coverage`, its width per axis from growth.width while the basis is empty, the
# nearest neighbour's afterwards). Normalized output; optimistic initial values of
# 100 = 1 / (1 - gamma), the most a reward of 1 per step can be worth; T = 1.0, the scale
# of the action gaps of those values. No unification. Issue 11's target, greedy mean return
# >= 475 within 50k steps, is met on 3 of 3 seeds: first at 5k / 15k / 10k, 276 / 500 / 500
# at 50k, 93 / 91 / 112 functions (T = 0.1: first at 35k / 15k / 5k, 298 / 403 / 500 at
# 50k; T = 2 as T = 1).
# Evaluated greedily on 100 episodes every 5k steps, as the DQN / QR-DQN / PPO configs.
env:
  id: CartPole-v1
  n_envs: 1
algo:
  name: eq
  policy: RBFPolicy
  kwargs:
    learning_rate: 0.25         # alpha (eq. 10)
    gamma: 0.99                 # discount (eq. 9), the Zoo's DQN's
    temperature: 1.0            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: gaussian             # no grid on an unbounded space: the basis starts empty
    normalize_output: true      # U = sum W B / sum B
    initial_value: 100.0        # optimistic: 1 / (1 - gamma)
budget:
  n_timesteps: 50000            # the Zoo's DQN budget on CartPole
  n_episodes: null
seeds: [0]
callbacks:
  growth:
    enabled: true
    coverage: 0.1               # insert at x more than 2.15 standard deviations from every centre
    width: [0.5, 0.5, 0.05, 0.5]  # std of the first function: cart position, velocity, pole angle, angular velocity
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
