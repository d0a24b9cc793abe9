# Tabular Q-learning on the goalie task: EQ with 8 rectangular cells, no unification.
env:
  id: eqsb3/Goalie-v0           # the goalie task
  n_envs: 1
algo:
  name: eq                      # Q-learning is EQ with a rectangular basis
  policy: RBFPolicy
  kwargs:
    learning_rate: 0.25         # alpha
    gamma: 0.99                 # discount
    temperature: 0.1            # T of the Boltzmann rule (eq. 27)
  policy_kwargs:
    basis: rectangular          # eq. 4: a Q-table over the angle
    grid: [8]                   # 8 cells of 22.5 degrees
    grid_bounds: [[90], [270]]  # where the angle lives: outside, the ball is in the goal (eq. 31)
budget:
  n_episodes: 300               # trials (shots)
seeds: [0]
callbacks:
  unification:
    enabled: false              # no merging
  checkpoint:
    save_freq: 10000            # env steps between checkpoints
  evaluation:
    at_trials: [10, 20, 50, 100, 200, 300]  # evaluation points (trials)
    n_episodes: 100             # random shots per point
    seed: 12345                 # the same shots as goalie_eq
    rules: [greedy, stochastic]
    n_envs: 10
logging:
  tensorboard: true
  progress_bar: auto
  log_interval: 1               # episodes between two rollout/* points
